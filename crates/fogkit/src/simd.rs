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

/// `[VIS] fn NAME<'a>(args) -> T = BODY;` defines NAME as BODY (an
/// `#[inline(always)]` function of the same arguments) compiled for the
/// widest vector unit the processor has: AVX2 where there is one, by
/// `pulp`'s safe runtime dispatch, SSE2 otherwise. The loops are the same
/// operations in the same order on every lane, so the same bits on every
/// processor (Rust never contracts a·b + c into an FMA); only the width
/// of the vector instructions that carry them differs.
macro_rules! dispatched {
    ($(#[$attr:meta])* $vis:vis fn $name:ident<'a>($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $body:path;) => {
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
            pulp::Arch::new().dispatch(Op { $($arg,)* _life: std::marker::PhantomData })
        }
    };
}
