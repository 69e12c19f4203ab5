//! Square root on the floating-point unit.
//!
//! The Cortex-M4F's FPv4-SP unit has `vsqrt.f32`, an IEEE 754 correctly
//! rounded single-precision square root (14 cycles, one instruction). The
//! pure-Rust `libm::sqrtf` that `nalgebra`'s `libm-force` feature calls on
//! a `no_std` target computes the same correctly rounded result in software
//! (~50 instructions). Stable Rust has no `core` square root, so
//! [`sqrt_f32`] calls a two-instruction assembly function (`vsqrt.f32`,
//! `bx lr`) on bare-metal hard-float Arm targets (`target_abi = "eabihf"`:
//! every such core has a VFP unit with `vsqrt.f32`) and `libm::sqrtf`
//! everywhere else (on x86-64 that is `sqrtss`, also correctly rounded).
//! The results are therefore the same bits on the host and on the firmware
//! for every input, NaN aside (both return a NaN for negative or NaN input;
//! the payload may differ).
//!
//! This is the only `unsafe` of the numeric crates, kept in its own crate.
#![no_std]

// The instruction lives in a two-instruction function written in assembly:
// rustc does not (yet) enable its `vfp2` feature for these targets, so an
// inline `asm!` with an `sreg` operand is refused, while the assembler, told
// the FPU with `.fpu`, accepts `vsqrt.f32`. Hard-float AAPCS: the argument
// and the result are in s0.
#[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
core::arch::global_asm!(
    ".fpu fpv4-sp-d16",
    ".section .text.pneu_fpu_vsqrtf,\"ax\",%progbits",
    ".global pneu_fpu_vsqrtf",
    ".type pneu_fpu_vsqrtf,%function",
    ".thumb_func",
    "pneu_fpu_vsqrtf:",
    "vsqrt.f32 s0, s0",
    "bx lr",
    ".size pneu_fpu_vsqrtf, . - pneu_fpu_vsqrtf",
);

#[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
extern "C" {
    /// `vsqrt.f32 s0, s0; bx lr` (above).
    fn pneu_fpu_vsqrtf(x: f32) -> f32;
}

/// `sqrt(x)`, correctly rounded: `vsqrt.f32` on bare-metal hard-float Arm
/// (Cortex-M4F/M7/M33), `libm::sqrtf` elsewhere.
#[inline(always)]
pub fn sqrt_f32(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf", target_os = "none"))]
    {
        // SAFETY: `pneu_fpu_vsqrtf` is the assembly function above: it
        // follows the hard-float AAPCS (argument and result in s0), executes
        // one `vsqrt.f32`, touches no memory and no other register, and
        // cannot fault (negative input gives a NaN and sets the FPSCR's
        // cumulative invalid-operation bit, which nothing here reads).
        unsafe { pneu_fpu_vsqrtf(x) }
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf", target_os = "none")))]
    {
        libm::sqrtf(x)
    }
}

/// `sqrt(x)` for any real scalar, on the FPU where there is one: for `f32`
/// [`sqrt_f32`], otherwise the scalar's own square root (for `f64`
/// `libm::sqrt`, `sqrtsd` on x86-64). The type test is resolved at compile
/// time.
#[inline(always)]
pub fn sqrt<T: nalgebra::RealField + Copy>(x: T) -> T {
    if let Some(v) = (&x as &dyn core::any::Any).downcast_ref::<f32>() {
        return nalgebra::convert(sqrt_f32(*v));
    }
    x.sqrt()
}

#[cfg(test)]
mod tests {
    use super::sqrt_f32;

    #[test]
    fn correctly_rounded_like_libm() {
        for x in [0.0f32, 1.0, 2.0, 1e-30, 3.4e38, 287.0, 0.8077, 1e-45] {
            assert_eq!(sqrt_f32(x).to_bits(), libm::sqrtf(x).to_bits());
        }
        assert!(sqrt_f32(-1.0).is_nan());
        assert!(sqrt_f32(f32::NAN).is_nan());
        assert_eq!(sqrt_f32(f32::INFINITY), f32::INFINITY);
    }

    #[test]
    fn generic_dispatch() {
        assert_eq!(super::sqrt(2.0f32).to_bits(), libm::sqrtf(2.0).to_bits());
        assert_eq!(super::sqrt(2.0f64).to_bits(), libm::sqrt(2.0).to_bits());
    }
}
