//! Runs a kernel over a batch: blocks of lanes on the widest path the CPU
//! has, a scalar tail, and threads over contiguous chunks.
//!
//! Determinism: a chunk holds a multiple of [`CHUNK_ALIGN`] configurations,
//! so the only configurations that fall in a tail are the batch's last
//! `n mod width`, whatever the thread count; and the tail rounds as the lanes
//! do (`Lanes<1, FUSED>` of the same path). Every configuration's answer
//! therefore depends on its own inputs and the path only.

// Index loops, not iterator closures: everything here must inline into the
// AVX2 context (see driver.rs), and closures are where inlining stops.
#![allow(clippy::needless_range_loop)]

use std::any::{Any, TypeId};
use std::cell::RefCell;

use super::lanes::{Lane, Lanes};
use super::{BatchOptions, SimdPath};

/// Chunks given to threads are multiples of this (the widest lane count).
const CHUNK_ALIGN: usize = 4;

/// A batch that stops at a configuration: which, and the kernel's reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Stopped {
    pub configuration: usize,
    pub joint: usize,
}

/// One algorithm on blocks of configurations.
pub(crate) trait Kernel: Sync {
    /// What one configuration's answer is made of (poses, numbers).
    type Out: Copy + Send;
    /// The lanes' workspace, made once per thread and kept for the next call.
    type Scratch<L: Lane>: 'static;
    /// Outputs per configuration.
    fn stride(&self) -> usize;
    /// A workspace for lanes `L`.
    fn scratch<L: Lane>(&self) -> Self::Scratch<L>;
    /// The sizes [`Kernel::scratch`] depends on: a kept workspace of the same
    /// sizes is reused (kernels overwrite what they read in every block).
    fn scratch_sizes(&self) -> [usize; 4];
    /// Configurations `first .. first + L::WIDTH` into `out` (their rows).
    fn block<L: Lane>(
        &self,
        scratch: &mut Self::Scratch<L>,
        first: usize,
        out: &mut [Self::Out],
    ) -> Result<(), Stopped>;
}

/// Runs `kernel` on configurations `0..n` into `out` (`n · stride` entries).
pub(crate) fn run<K: Kernel>(
    kernel: &K,
    n: usize,
    out: &mut [K::Out],
    options: &BatchOptions,
) -> Result<(), Stopped> {
    let stride = kernel.stride();
    debug_assert_eq!(out.len(), n * stride);
    let threads = options.threads_for(n);
    if threads <= 1 || stride == 0 {
        return run_chunk(kernel, 0, n, out, options.simd);
    }
    let per = n.div_ceil(threads).next_multiple_of(CHUNK_ALIGN);
    let chunks = n.div_ceil(per);
    let mut results: Vec<Result<(), Stopped>> = vec![Ok(()); chunks];
    // rayon's pool, started once: a split costs microseconds, a thread start tens.
    rayon::scope(|scope| {
        for ((c, rows), result) in out.chunks_mut(per * stride).enumerate().zip(&mut results) {
            let count = rows.len() / stride;
            scope.spawn(move |_| *result = run_chunk(kernel, c * per, count, rows, options.simd));
        }
    });
    // The first configuration that stopped, as one thread would have found it.
    results.into_iter().find(Result::is_err).unwrap_or(Ok(()))
}

/// One thread's contiguous configurations, on the path `simd` allows.
fn run_chunk<K: Kernel>(
    kernel: &K,
    first: usize,
    count: usize,
    out: &mut [K::Out],
    simd: SimdPath,
) -> Result<(), Stopped> {
    #[cfg(target_arch = "x86_64")]
    if simd == SimdPath::Auto {
        if let Some(avx2) = pulp::x86::V3::try_new() {
            return avx2.vectorize(Avx2Blocks {
                kernel,
                first,
                count,
                out,
            });
        }
    }
    let _ = simd;
    blocks::<K, Lanes<2, false>, Lanes<1, false>>(kernel, first, count, out)
}

/// The call `pulp` runs with AVX2 and FMA enabled; everything it calls is
/// inlined into it, so that the lanes' loops compile to those instructions.
#[cfg(target_arch = "x86_64")]
struct Avx2Blocks<'a, K: Kernel> {
    kernel: &'a K,
    first: usize,
    count: usize,
    out: &'a mut [K::Out],
}

#[cfg(target_arch = "x86_64")]
impl<K: Kernel> pulp::NullaryFnOnce for Avx2Blocks<'_, K> {
    type Output = Result<(), Stopped>;
    #[inline(always)]
    fn call(self) -> Self::Output {
        blocks::<K, Lanes<4, true>, Lanes<1, true>>(self.kernel, self.first, self.count, self.out)
    }
}

/// Full blocks of `W`, then the tail one configuration at a time in `T`.
#[inline(always)]
fn blocks<K: Kernel, W: Lane, T: Lane>(
    kernel: &K,
    first: usize,
    count: usize,
    out: &mut [K::Out],
) -> Result<(), Stopped> {
    let stride = kernel.stride();
    let full = count / W::WIDTH * W::WIDTH;
    if full > 0 {
        let mut scratch = take_scratch::<K, W>(kernel);
        for (b, rows) in out[..full * stride]
            .chunks_exact_mut(W::WIDTH * stride)
            .enumerate()
        {
            kernel.block(&mut scratch, first + b * W::WIDTH, rows)?;
        }
        keep_scratch::<K, W>(kernel, scratch);
    }
    if full < count {
        let mut tail = take_scratch::<K, T>(kernel);
        for (b, row) in out[full * stride..].chunks_exact_mut(stride).enumerate() {
            kernel.block(&mut tail, first + full + b, row)?;
        }
        keep_scratch::<K, T>(kernel, tail);
    }
    Ok(())
}

/// A kept workspace: its type, the sizes it was made for, the workspace.
type Kept = (TypeId, [usize; 4], Box<dyn Any>);

thread_local! {
    /// Each thread's kept workspaces: by workspace type, with the sizes it
    /// was made for. A call of one configuration then allocates nothing
    /// (a Python user's single call was a third workspace allocation).
    static KEPT: RefCell<Vec<Kept>> = const { RefCell::new(Vec::new()) };
}

/// This thread's kept workspace for `kernel` and lanes `L`, or a new one.
/// (Taken out while in use: a kernel that stops early simply drops it.)
fn take_scratch<K: Kernel, L: Lane>(kernel: &K) -> Box<K::Scratch<L>> {
    let id = TypeId::of::<K::Scratch<L>>();
    let sizes = kernel.scratch_sizes();
    let kept = KEPT.with(|k| {
        let mut k = k.borrow_mut();
        let at = k.iter().position(|e| e.0 == id && e.1 == sizes)?;
        Some(k.remove(at))
    });
    match kept.map(|(_, _, b)| b.downcast::<K::Scratch<L>>()) {
        Some(Ok(scratch)) => scratch,
        _ => Box::new(kernel.scratch::<L>()),
    }
}

/// Keeps `scratch` for this thread's next call of the same kernel and lanes.
fn keep_scratch<K: Kernel, L: Lane>(kernel: &K, scratch: Box<K::Scratch<L>>) {
    let id = TypeId::of::<K::Scratch<L>>();
    let sizes = kernel.scratch_sizes();
    KEPT.with(|k| {
        let mut k = k.borrow_mut();
        // A few models and kernels at a time: the oldest goes first.
        if k.len() >= KEPT_WORKSPACES {
            k.remove(0);
        }
        k.push((id, sizes, scratch));
    });
}

/// Workspaces a thread keeps (a few kilobytes each).
const KEPT_WORKSPACES: usize = 16;

/// Rows `first .. first + L::WIDTH` of a row-per-configuration matrix
/// (`width` entries a row), transposed into lanes: `into[k]` holds entry `k`.
#[inline(always)]
pub(crate) fn load_rows<L: Lane>(rows: &[f64], width: usize, first: usize, into: &mut [L]) {
    for (k, x) in into.iter_mut().enumerate() {
        for l in 0..L::WIDTH {
            x.set(l, rows[(first + l) * width + k]);
        }
    }
}

/// Lanes back into rows: `out[l · width + k] = from[k].lane(l)`.
#[inline(always)]
pub(crate) fn store_rows<L: Lane>(from: &[L], width: usize, out: &mut [f64]) {
    for (k, x) in from.iter().enumerate() {
        for l in 0..L::WIDTH {
            out[l * width + k] = x.lane(l);
        }
    }
}
