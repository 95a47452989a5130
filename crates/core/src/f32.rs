//! The f32 twin of [`crate::f64`], for parity with the GPU. Generated from the same source (`src/template/`).

/// The scalar type of this precision.
pub type Real = f32;
/// The vector type of this precision.
pub type Vec3 = glam::Vec3;
/// The 2-D vector type of this precision (cross-sections of curved glass).
pub type Vec2 = glam::Vec2;
/// The 3 x 3 matrix type of this precision (Jacobians).
pub type Mat3 = glam::Mat3;

/// Float functions through `std` or `libm`: the one place that chooses.
pub(crate) mod math {
    #[cfg(feature = "std")]
    #[allow(dead_code)]
    mod imp {
        pub fn sqrt(x: f32) -> f32 {
            x.sqrt()
        }
        pub fn abs(x: f32) -> f32 {
            x.abs()
        }
        pub fn atan2(y: f32, x: f32) -> f32 {
            y.atan2(x)
        }
        pub fn atan(x: f32) -> f32 {
            x.atan()
        }
        pub fn ln(x: f32) -> f32 {
            x.ln()
        }
        pub fn exp(x: f32) -> f32 {
            x.exp()
        }
        pub fn sin(x: f32) -> f32 {
            x.sin()
        }
        pub fn cos(x: f32) -> f32 {
            x.cos()
        }
        pub fn round(x: f32) -> f32 {
            x.round()
        }
    }
    #[cfg(not(feature = "std"))]
    #[allow(dead_code)]
    mod imp {
        pub fn sqrt(x: f32) -> f32 {
            libm::sqrtf(x)
        }
        pub fn abs(x: f32) -> f32 {
            libm::fabsf(x)
        }
        pub fn atan2(y: f32, x: f32) -> f32 {
            libm::atan2f(y, x)
        }
        pub fn atan(x: f32) -> f32 {
            libm::atanf(x)
        }
        pub fn ln(x: f32) -> f32 {
            libm::logf(x)
        }
        pub fn exp(x: f32) -> f32 {
            libm::expf(x)
        }
        pub fn sin(x: f32) -> f32 {
            libm::sinf(x)
        }
        pub fn cos(x: f32) -> f32 {
            libm::cosf(x)
        }
        pub fn round(x: f32) -> f32 {
            libm::roundf(x)
        }
    }
    #[allow(unused_imports)]
    pub use imp::*;
}

include!("template/modules.rs");
