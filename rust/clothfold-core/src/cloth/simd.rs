//! Hot loops compiled a second time for AVX2, chosen at run time.
//!
//! The compiler never fuses a multiply and an add on its own, so the AVX2 build performs the
//! same floating-point operations in the same order as the baseline one (only with
//! three-operand instructions, which save the register copies of SSE2): both give
//! bit-identical results, on any processor.

/// `avx2_dispatch! { fn name(args) -> ret as kernel { body } }` defines `kernel`, the body as
/// an `#[inline(always)]` function, and `name`, which runs it compiled for AVX2 when the
/// processor has it and as `kernel` otherwise.
macro_rules! avx2_dispatch {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? as $kernel:ident
        $body:block
    ) => {
        #[inline(always)]
        fn $kernel($($arg: $ty),*) $(-> $ret)? $body

        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    $kernel($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the processor supports AVX2, checked just above.
                    return unsafe { avx2($($arg),*) };
                }
            }
            $kernel($($arg),*)
        }
    };
}

pub(crate) use avx2_dispatch;
