// The instruction set of the rasteriser's rows of 8 voxels (vdb/SplatRowKernels.h).
#pragma once

namespace aniso {

/// Scalar (any target), SSE2 (x86-64), AVX2 (x86-64 processors that have it, chosen at run
/// time): the same arithmetic in the same order, so all give the same bits.
enum class RowCode { Fastest, Avx2, Sse2, Scalar };

/// The one Fastest stands for on this processor: Avx2 where built and supported, else Sse2
/// where built, else Scalar.
RowCode fastestRowCode();
/// `requested`, or the fastest this build and processor can run for Fastest and for a code
/// they cannot (Avx2 without AVX2, Sse2 on another target).
RowCode usableRowCode(RowCode requested);

}  // namespace aniso
