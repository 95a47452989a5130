//! The light the renderer leaves out: per pixel, the share of its eye rays' weight that no drawn
//! class carries to its end (paths of more events than `max_events`, a box's deep classes that
//! carry too little light to be kept, a drinking glass's paths that mix a wall and a cap of more
//! than `prepare::MIXED_EVENTS` events or too little light, paths that meet a second primitive,
//! the lightest classes of a pixel where more than `PARTS - 1` meet, and paths cut at the
//! classifier's event limit). The renderer draws that light as the background, but for the cut
//! paths; the fidelity command reports it beside the error it causes.
//!
//! A cut path counts as left out although the renderer gives its light to the class of the path
//! so far ([`CutBranches::ToPrefix`]), whose layer draws what the last segment meets: an object
//! inside the glass or in a cup, else the background. So the measure is neither bound of what the
//! image lacks. It counts too much where a cut path's last segment meets an object (the
//! paperweight's block in its ball: 0.35 % of its glass's light is cut, some of it drawn), and
//! too little where a kept class's layer has no texel at a pixel (a hole in its tessellated
//! image, which shows the background and is counted by the FLIP error, not here). Its packing is
//! not quite the renderer's either: the renderer's cut entries take some of a pixel's `PARTS - 1`
//! places. Counting every cut path as drawn, as the renderer's classification does, made the
//! drinking glass with its mixed classes cut at 4 events seem to leave 6.6 % of its light out
//! where 13.2 % was, less than the 9.8 % of 5 events.

use super::classify::CutBranches;
use super::render::RenderOptions;
use super::{Gpu, GpuError, prepare};
use crate::scene::Scene;

/// Per output pixel (row-major, `opts.width x opts.height`), the share of the light of its
/// `supersample x supersample` eye rays that the renderer with `opts` leaves out, 0 to 1: the
/// weight its exact classification (on the GPU, the renderer's own but for the cut branches,
/// [`CutBranches::ToBackground`]) gives the background slot, averaged over the pixel's samples.
pub fn undrawn_light(gpu: &Gpu, scene: &Scene, opts: &RenderOptions) -> Result<Vec<f32>, GpuError> {
    opts.validate()?;
    scene.validate()?;
    let ss = opts.supersample;
    let (w, h) = (opts.width * ss, opts.height * ss);
    let view = gpu.checked("the classification", || {
        prepare::classify_view(
            gpu,
            scene,
            opts.max_events,
            (w, h),
            CutBranches::ToBackground,
            &mut super::laps::Laps::new(),
        )
    })?;
    let (packed, slots) = (view.weights, view.slots);
    let background = slots.background();
    let parts = super::classify::PARTS;
    let mut out = vec![0.0f32; (opts.width * opts.height) as usize];
    for (sample, entries) in packed.chunks_exact(parts).enumerate() {
        let (sx, sy) = (sample as u32 % w, sample as u32 / w);
        let left: u32 = entries
            .iter()
            .filter(|&&e| e != u32::MAX && e >> 16 == background)
            .map(|&e| e & 0xffff)
            .sum();
        out[((sy / ss) * opts.width + sx / ss) as usize] += left as f32 / 65535.0;
    }
    let per = (ss * ss) as f32;
    out.iter_mut().for_each(|x| *x = (*x / per).min(1.0));
    Ok(out)
}
