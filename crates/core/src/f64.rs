//! The f64 reference solvers. Generated from the same source as [`crate::f32`] (`src/template/`).

/// The scalar type of this precision.
pub type Real = f64;
/// The vector type of this precision.
pub type Vec3 = glam::DVec3;
/// The 2-D vector type of this precision (cross-sections of curved glass).
pub type Vec2 = glam::DVec2;
/// The 3 x 3 matrix type of this precision (Jacobians).
pub type Mat3 = glam::DMat3;

/// Float functions through `std` or `libm`: the one place that chooses.
pub(crate) mod math {
    #[cfg(feature = "std")]
    #[allow(dead_code)]
    mod imp {
        pub fn sqrt(x: f64) -> f64 {
            x.sqrt()
        }
        pub fn abs(x: f64) -> f64 {
            x.abs()
        }
        pub fn atan2(y: f64, x: f64) -> f64 {
            y.atan2(x)
        }
        pub fn atan(x: f64) -> f64 {
            x.atan()
        }
        pub fn ln(x: f64) -> f64 {
            x.ln()
        }
        pub fn exp(x: f64) -> f64 {
            x.exp()
        }
        pub fn sin(x: f64) -> f64 {
            x.sin()
        }
        pub fn cos(x: f64) -> f64 {
            x.cos()
        }
        pub fn round(x: f64) -> f64 {
            x.round()
        }
    }
    #[cfg(not(feature = "std"))]
    #[allow(dead_code)]
    mod imp {
        pub fn sqrt(x: f64) -> f64 {
            libm::sqrt(x)
        }
        pub fn abs(x: f64) -> f64 {
            libm::fabs(x)
        }
        pub fn atan2(y: f64, x: f64) -> f64 {
            libm::atan2(y, x)
        }
        pub fn atan(x: f64) -> f64 {
            libm::atan(x)
        }
        pub fn ln(x: f64) -> f64 {
            libm::log(x)
        }
        pub fn exp(x: f64) -> f64 {
            libm::exp(x)
        }
        pub fn sin(x: f64) -> f64 {
            libm::sin(x)
        }
        pub fn cos(x: f64) -> f64 {
            libm::cos(x)
        }
        pub fn round(x: f64) -> f64 {
            libm::round(x)
        }
    }
    #[allow(unused_imports)]
    pub use imp::*;
}

include!("template/modules.rs");
