//! Runtime dispatch to the processor's widest vector unit, without
//! `unsafe` in this crate: the [`dispatched!`] kernels.
//!
//! The release build targets plain x86-64 (SSE2), so that one binary runs
//! everywhere; `pulp` (a well-kept crate of safe SIMD abstractions) detects
//! AVX2 at run time and runs a kernel compiled for it there (on other
//! processors, pulp's own choice, or the plain build). Only the width of
//! the vector instructions changes: each lane does the same operations in
//! the same order, so the results are the same bits on every processor.
//! What a kernel must not use inside: `f64::min`/`max` where a tie of
//! zeros can decide the result (which zero they return is left to the
//! instructions; `Summary::of` takes such signs outside), and any reduction
//! whose order the compiler may choose (none: Rust does not reassociate).
//! Each dispatched kernel has a test against its loops compiled for the
//! baseline, bit for bit.
//!
//! **AVX-512.** Kernels declared `wide` (the deviation sweeps' second and
//! third differences, whose loops are 32 independent lanes) run on
//! AVX-512 (pulp's x86-v4) on AMD processors of family 1Ah (Zen 5), whose
//! vector units are 512 bits wide and where it was measured to pay, and on
//! later AMD families, taken to be like it (not measured).
//! There a whole `fogkit allan` of 10⁷ samples took 0.084 s against
//! 0.092 s on AVX2 for oadev and 0.084 s against 0.109 s for ohdev
//! (BENCHMARKS.md, "session 10"); on a Skylake-SP Xeon the same kernels
//! were slower on AVX-512 (83 against 50 ms, "session 4"), and with every
//! kernel on AVX-512 the mdev scans were slower even on Zen 5 (0.248
//! against 0.197 s), so every other kernel stays on AVX2. The
//! environment variable `FOGKIT_SIMD` overrides the choice: `avx2` never
//! takes AVX-512, `avx512` takes it wherever the processor has it. The
//! bits are the same either way.

/// `[VIS] fn NAME<'a>(args) -> T = BODY;` defines NAME as BODY (an
/// `#[inline(always)]` function of the same arguments) compiled for the
/// processor's vector unit: AVX2 where there is one, by `pulp`'s safe
/// runtime dispatch, SSE2 otherwise; `wide: [VIS] fn …` also AVX-512
/// where it pays ([`wide_arch`]). The loops are the same operations in the
/// same order on every lane, so the same bits on every processor (Rust
/// never contracts a·b + c into an FMA); only the width of the vector
/// instructions that carry them differs.
macro_rules! dispatched {
    (@def $arch:expr; $(#[$attr:meta])* $vis:vis fn $name:ident<'a>($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $body:path;) => {
        $(#[$attr])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name<'a>($($arg: $ty),*) -> $ret {
            struct Op<'a> {
                $($arg: $ty,)*
                _life: std::marker::PhantomData<&'a ()>,
            }
            impl<'a> pulp::WithSimd for Op<'a> {
                type Output = $ret;
                #[inline(always)]
                fn with_simd<S: pulp::Simd>(self, _: S) -> $ret {
                    let Op { $($arg,)* .. } = self;
                    $body($($arg),*)
                }
            }
            $arch.dispatch(Op { $($arg,)* _life: std::marker::PhantomData })
        }
    };
    (wide: $($def:tt)*) => {
        dispatched!(@def $crate::simd::wide_arch(); $($def)*);
    };
    ($($def:tt)*) => {
        dispatched!(@def $crate::simd::arch(); $($def)*);
    };
}

/// The instruction set of the [`dispatched!`] kernels: AVX2 where the
/// processor has it (pulp's choice below AVX-512 on x86, its own choice
/// elsewhere).
#[inline]
pub(crate) fn arch() -> pulp::Arch {
    #[cfg(target_arch = "x86_64")]
    {
        match pulp::x86::V3::try_new() {
            Some(v3) => pulp::Arch::V3(v3),
            None => pulp::Arch::Scalar,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        pulp::Arch::new()
    }
}

/// The instruction set of the `wide` [`dispatched!`] kernels: AVX-512
/// where [`avx512_pays`], else [`arch`].
#[inline]
pub(crate) fn wide_arch() -> pulp::Arch {
    #[cfg(target_arch = "x86_64")]
    if avx512_pays() {
        if let Some(v4) = pulp::x86::V4::try_new() {
            return pulp::Arch::V4(v4);
        }
    }
    arch()
}

/// Whether the `wide` kernels take AVX-512 here (module docs): on AMD
/// family 1Ah and later, or as `FOGKIT_SIMD` says. Decided once.
#[cfg(target_arch = "x86_64")]
fn avx512_pays() -> bool {
    static PAYS: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *PAYS.get_or_init(|| {
        avx512_choice(std::env::var("FOGKIT_SIMD").ok().as_deref(), || {
            let id = raw_cpuid::CpuId::new();
            let amd = id
                .get_vendor_info()
                .is_some_and(|v| v.as_str() == "AuthenticAMD");
            let family = id.get_feature_info().map_or(0, |f| f.family_id());
            (amd, family)
        })
    })
}

/// [`avx512_pays`]' rule: the override `FOGKIT_SIMD` if it is `avx2` or
/// `avx512`, else (vendor is AMD, family) of the processor.
#[cfg(target_arch = "x86_64")]
fn avx512_choice(over: Option<&str>, processor: impl FnOnce() -> (bool, u8)) -> bool {
    match over {
        Some("avx2") => false,
        Some("avx512") => true,
        _ => {
            let (amd, family) = processor();
            amd && family >= 0x1A
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::avx512_choice;

    #[test]
    fn avx512_on_zen5_and_later_or_as_told() {
        let on = |amd: bool, family: u8| avx512_choice(None, || (amd, family));
        assert!(on(true, 0x1A));
        assert!(on(true, 0x1B));
        assert!(!on(true, 0x19)); // Zen 3 (no AVX-512) and Zen 4 (not measured)
        assert!(!on(false, 0x1A)); // Intel: slower on Skylake-SP
        assert!(!avx512_choice(Some("avx2"), || (true, 0x1A)));
        assert!(avx512_choice(Some("avx512"), || (false, 6)));
        assert!(on(true, 0x1A) == avx512_choice(Some("other"), || (true, 0x1A)));
    }
}
