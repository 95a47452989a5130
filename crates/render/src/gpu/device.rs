//! Choosing the adapter and opening the device.
use std::fmt;

/// Which graphics API to ask for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// A hardware adapter if there is one, else lavapipe (Vulkan on the CPU), else GL on llvmpipe;
    /// `WGPU_BACKEND` narrows the search.
    #[default]
    Auto,
    /// Vulkan only.
    Vulkan,
    /// OpenGL / GLES only.
    Gl,
}

/// Why no GPU could be used.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter matched.
    #[error("no GPU adapter found{0} (install mesa-vulkan-drivers for lavapipe, or libegl1 for GL)")]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("the adapter {adapter} refused a device: {message}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// Why.
        message: String,
    },
    /// A buffer could not be read back, or the device was lost.
    #[error("GPU work failed: {0}")]
    Work(String),
    /// The work does not fit the adapter's limits.
    #[error("too large for this adapter: {0}")]
    Limits(String),
    /// wgpu refused the work (a validation error: a bug of ours, or limits it checks itself).
    #[error("the GPU refused {what}: {message}")]
    Refused {
        /// What was being done.
        what: String,
        /// wgpu's message.
        message: String,
    },
    /// The device ran out of memory.
    #[error("the GPU ran out of memory during {0}")]
    OutOfMemory(String),
    /// The device was lost (a driver reset, a removed GPU, or `destroy`); [`Gpu::revive`] opens
    /// a new one on the same adapter.
    #[error("the GPU device was lost during {what}: {reason}")]
    Lost {
        /// What was being done.
        what: String,
        /// The driver's reason.
        reason: String,
    },
    /// The scene is not one the renderer can draw ([`crate::Scene::validate`]).
    #[error("{0}")]
    Scene(#[from] crate::SceneError),
    /// An option is outside its range ([`super::render::RenderOptions::validate`]).
    #[error("render options: {0}")]
    Options(#[from] crate::OptionError),
}

/// A device and its queue, with what was chosen. Cloning shares the device.
#[derive(Clone)]
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, type and backend.
    pub info: wgpu::AdapterInfo,
    /// The adapter, where this side opened the device (to open a new one when it is lost).
    adapter: Option<wgpu::Adapter>,
    /// The limits asked for.
    limits: wgpu::Limits,
    /// Set, with the driver's reason, when the device is lost.
    lost: std::sync::Arc<std::sync::Mutex<Option<String>>>,
    /// The pipelines compiled on this device (a new device starts empty).
    pipelines: super::pipelines::PipelineCache,
}

impl fmt::Debug for Gpu {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Gpu({} on {:?})", self.info.name, self.info.backend)
    }
}

/// The preference of an adapter, lowest first: hardware first, then lavapipe (Vulkan on the CPU),
/// then GL.
pub fn rank(info: &wgpu::AdapterInfo) -> u32 {
    use wgpu::DeviceType::*;
    match (info.device_type, info.backend) {
        (DiscreteGpu, _) => 0,
        (IntegratedGpu, _) => 1,
        (VirtualGpu, _) => 2,
        (Cpu, wgpu::Backend::Vulkan) => 3,
        (_, wgpu::Backend::Gl) => 5,
        _ => 4,
    }
}

/// The adapter name asked for: `explicit`, else `WGPU_ADAPTER_NAME`, lower case.
pub fn wanted_name(explicit: Option<&str>) -> Option<String> {
    explicit
        .map(str::to_string)
        .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
        .map(|s| s.to_lowercase())
}

/// The best of `adapters` by [`rank`] (the first of equals) among those whose name contains
/// `name` (lower case, see [`wanted_name`]), if any.
pub fn choose(
    adapters: impl IntoIterator<Item = wgpu::Adapter>,
    name: Option<&str>,
) -> Option<wgpu::Adapter> {
    adapters
        .into_iter()
        .filter(|a| name.is_none_or(|n| a.get_info().name.to_lowercase().contains(n)))
        .min_by_key(|a| rank(&a.get_info()))
}

impl Gpu {
    /// Opens a device. `adapter` (or `WGPU_ADAPTER_NAME`) picks one whose name contains it,
    /// ignoring case; `WGPU_BACKEND` narrows [`Backend::Auto`].
    pub fn new(backend: Backend, adapter: Option<&str>) -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = match backend {
            Backend::Vulkan => wgpu::Backends::VULKAN,
            Backend::Gl => wgpu::Backends::GL,
            Backend::Auto if std::env::var_os("WGPU_BACKEND").is_some() => desc.backends,
            Backend::Auto => wgpu::Backends::all(),
        };
        let backends = desc.backends;
        let instance = wgpu::Instance::new(desc);
        let name = wanted_name(adapter);
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let Some(chosen) = choose(adapters, name.as_deref()) else {
            let what = match &name {
                Some(n) => format!(" named like {n:?} for {backends:?}"),
                None => format!(" for {backends:?}"),
            };
            return Err(GpuError::NoAdapter(what));
        };
        Self::from_adapter(&chosen)
    }

    /// Opens a device on a given adapter, with the adapter's own limits (wgpu's defaults cap
    /// storage buffers at 128 MiB and GL at WebGL2 levels).
    pub fn from_adapter(adapter: &wgpu::Adapter) -> Result<Self, GpuError> {
        Self::with_limits(adapter, adapter.limits())
    }

    /// Opens a device on a given adapter with the given limits (lower than the adapter's to test
    /// what does not fit; an adapter refuses more than its own).
    pub fn with_limits(adapter: &wgpu::Adapter, limits: wgpu::Limits) -> Result<Self, GpuError> {
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(
            adapter.request_device(&Self::descriptor(adapter, limits.clone())),
        )
        .map_err(|e| GpuError::Device {
            adapter: info.name.clone(),
            message: e.to_string(),
        })?;
        let mut gpu = Self::from_parts(device, queue, info);
        gpu.adapter = Some(adapter.clone());
        gpu.limits = limits;
        Ok(gpu)
    }

    /// The device this library asks for: `limits`, and timestamps (to time the frames) and f32
    /// blending (to sum the layers) where the adapter has them. For a program that opens the
    /// device itself and hands it over with [`Gpu::from_parts`].
    pub fn descriptor(adapter: &wgpu::Adapter, limits: wgpu::Limits) -> wgpu::DeviceDescriptor<'static> {
        wgpu::DeviceDescriptor {
            label: Some("vitreous"),
            required_limits: limits,
            required_features: adapter.features()
                & (wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::FLOAT32_BLENDABLE),
            ..Default::default()
        }
    }

    /// Wraps a device and queue the caller already has (its own wgpu program). A lost device is
    /// reported, but only [`Gpu::with_limits`] and [`Gpu::new`] can open a new one.
    pub fn from_parts(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        let lost = std::sync::Arc::new(std::sync::Mutex::new(None));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut l) = flag.lock() {
                *l = Some(format!("{reason:?}: {message}"));
            }
        });
        let limits = device.limits();
        Self {
            device,
            queue,
            info,
            adapter: None,
            limits,
            lost,
            pipelines: Default::default(),
        }
    }

    /// The adapter, where this side opened the device.
    pub fn adapter(&self) -> Option<&wgpu::Adapter> {
        self.adapter.as_ref()
    }

    /// The driver's reason when the device has been lost, else `None`.
    pub fn lost(&self) -> Option<String> {
        self.lost.lock().ok().and_then(|l| l.clone())
    }

    /// Opens a new device on the same adapter, with the same limits, when this one is lost
    /// (returns whether it did). What was prepared on the lost device must be prepared again.
    pub fn revive(&mut self) -> Result<bool, GpuError> {
        if self.lost().is_none() {
            return Ok(false);
        }
        let Some(adapter) = self.adapter.clone() else {
            return Err(GpuError::Lost {
                what: "reopening the device".into(),
                reason: "the device was handed over by the program, which must open a new one".into(),
            });
        };
        *self = Self::with_limits(&adapter, self.limits.clone())?;
        Ok(true)
    }

    /// Waits until the submission `index` has run (`None`: the latest). A renderer on a device
    /// that a program also submits to (eframe's UI, each repaint) waits for its own work alone:
    /// the latest submission may be the program's frame, queued behind it.
    pub(crate) fn wait_for(&self, index: Option<wgpu::SubmissionIndex>) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: index,
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| GpuError::Work(e.to_string()))
    }

    /// Maps a `MAP_READ` buffer after the submitted work, waits, and returns its bytes.
    pub fn read_mapped(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        self.read_mapped_as(buffer)
    }

    /// [`Gpu::read_mapped`] as values of `T`, copied once out of the mapping (which is aligned for
    /// any `T` of at most 16 bytes: wgpu maps at offsets of `MAP_ALIGNMENT`).
    pub fn read_mapped_as<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer) -> Result<Vec<T>, GpuError> {
        self.read_mapped_after(buffer, None)
    }

    /// [`Gpu::read_mapped_as`], waiting only for the submission `after` (else for the latest):
    /// on a device the program shares (eframe's), not for the frames it submitted since.
    pub(crate) fn read_mapped_after<T: bytemuck::Pod>(
        &self,
        buffer: &wgpu::Buffer,
        after: Option<wgpu::SubmissionIndex>,
    ) -> Result<Vec<T>, GpuError> {
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait_for(after)?;
        rx.recv()
            .map_err(|e| GpuError::Work(e.to_string()))?
            .map_err(|e| GpuError::Work(e.to_string()))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| GpuError::Work(e.to_string()))?;
            bytemuck::try_cast_slice::<u8, T>(&view)
                .map(<[T]>::to_vec)
                .map_err(|e| GpuError::Work(format!("a mapped buffer: {e}")))
        };
        buffer.unmap();
        out
    }

    /// A 2-D texture of one level and one sample (a render target, a layer, a presented frame).
    pub fn texture_2d(
        &self,
        label: &str,
        (width, height): (u32, u32),
        format: wgpu::TextureFormat,
        usage: wgpu::TextureUsages,
    ) -> wgpu::Texture {
        self.texture_layers(label, (width, height), 1, format, usage)
    }

    /// A 2-D texture of `layers` layers, one mip level, one sample.
    pub fn texture_layers(
        &self,
        label: &str,
        (width, height): (u32, u32),
        layers: u32,
        format: wgpu::TextureFormat,
        usage: wgpu::TextureUsages,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: layers,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    }

    /// Copies a texture's first level back, rows tightly packed (the copy pads them to 256 bytes).
    pub fn read_texture(&self, texture: &wgpu::Texture) -> Result<Vec<u8>, GpuError> {
        let (w, h) = (texture.width(), texture.height());
        let texel = texture
            .format()
            .block_copy_size(Some(wgpu::TextureAspect::All))
            .ok_or_else(|| GpuError::Work(format!("{:?} cannot be read back", texture.format())))?;
        let packed = (w * texel) as usize;
        let row = (w * texel).div_ceil(256) * 256;
        let buf = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: (row * h) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("read") });
        enc.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([enc.finish()]);
        let data = self.read_mapped(&buf)?;
        Ok((0..h as usize)
            .flat_map(|j| data[j * row as usize..j * row as usize + packed].iter().copied())
            .collect())
    }

    /// A compute pipeline of one of [`super::SHADERS`], entry point `main`, layout from the shader.
    pub fn compute_pipeline(&self, shader: &str) -> wgpu::ComputePipeline {
        self.compute_variant(shader, &[])
    }

    /// [`Gpu::compute_pipeline`] with values for the shader's override constants: a variant
    /// compiled for what a scene has.
    /// Compiled once per device: a second call with the same shader and constants returns the
    /// first's pipeline.
    pub fn compute_variant(&self, shader: &str, constants: &[(&str, f64)]) -> wgpu::ComputePipeline {
        self.pipelines
            .compute(super::pipelines::key(shader, constants), || {
                self.compile_compute(shader, constants)
            })
    }

    /// The device's pipeline cache (for render pipelines, and to count what was compiled).
    pub fn pipelines(&self) -> &super::pipelines::PipelineCache {
        &self.pipelines
    }

    fn compile_compute(&self, shader: &str, constants: &[(&str, f64)]) -> wgpu::ComputePipeline {
        let src = super::SHADERS
            .iter()
            .find(|s| s.0 == shader)
            .map(|s| s.1)
            .unwrap_or_default();
        let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(shader),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        self.device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(shader),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants,
                    ..Default::default()
                },
                cache: None,
            })
    }

    /// Runs `work` with wgpu's validation and out-of-memory errors captured (by error scopes on
    /// this thread) and returned as [`GpuError`]s instead of wgpu's default handler's panic.
    /// A lost device (before or during the work) is [`GpuError::Lost`].
    pub fn checked<T>(&self, what: &str, work: impl FnOnce() -> Result<T, GpuError>) -> Result<T, GpuError> {
        let lost = |reason| GpuError::Lost {
            what: what.to_string(),
            reason,
        };
        // A loss is reported by the device's callback, which runs when the device is polled.
        let _ = self.device.poll(wgpu::PollType::Poll);
        if let Some(reason) = self.lost() {
            return Err(lost(reason));
        }
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        // wgpu's own helpers panic on some failures of a lost device (a buffer mapped at
        // creation): that, too, is an error here.
        let out = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)) {
            Ok(out) => out,
            Err(p) => Err(GpuError::Work(format!(
                "wgpu failed during {what}: {}",
                crate::panic_message(p.as_ref())
            ))),
        };
        let _ = self.device.poll(wgpu::PollType::Poll);
        let refused = pollster::block_on(validation.pop());
        let memory = pollster::block_on(oom.pop());
        if let Some(reason) = self.lost() {
            return Err(lost(reason));
        }
        if let Some(e) = refused {
            return Err(GpuError::Refused {
                what: what.to_string(),
                message: e.to_string(),
            });
        }
        if memory.is_some() {
            return Err(GpuError::OutOfMemory(what.to_string()));
        }
        out
    }

    /// `"name (backend, type)"`.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }
}
