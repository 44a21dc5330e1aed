// exshade/common/lanes.h — 4-lane float vectors (GCC's and clang's vector extension) and the few
// operations the batched shaders need.
// Contract: every operation is the IEEE operation lane by lane (add, multiply, divide, square
// root, compare, select), so code written with the same operations in the same order as a scalar
// function gives each lane the scalar function's bits (no fused multiply-add unless the build
// turns it on for both). Comparisons give I4 masks (all bits set where true); select(m, a, b) is
// a where m, else b.
#pragma once
#include "common/inline.h"
#include <cmath>
#include <cstdint>
#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace exshade::lanes {

typedef float F4 __attribute__((vector_size(16)));
typedef int32_t I4 __attribute__((vector_size(16)));

EXSHADE_ALWAYS_INLINE F4 splat(float x) { return F4{x, x, x, x}; }

EXSHADE_ALWAYS_INLINE F4 sqrt(F4 x)
{
#if defined(__SSE__)
    return F4(_mm_sqrt_ps(__m128(x)));
#else
    return F4{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])};
#endif
}

EXSHADE_ALWAYS_INLINE F4 select(I4 m, F4 a, F4 b) { return F4((I4(a) & m) | (I4(b) & ~m)); }

/// std::clamp(x, lo, hi) lane by lane: x < lo ? lo : hi < x ? hi : x (a NaN stays a NaN).
EXSHADE_ALWAYS_INLINE F4 clamp(F4 x, F4 lo, F4 hi) { return select(x < lo, lo, select(hi < x, hi, x)); }

// The same operations on a plain float, so that one template body (T = float or F4) serves the
// scalar and the 4-lane paths with the same operations in the same order.
EXSHADE_ALWAYS_INLINE float splatAs(float x, float) { return x; }
EXSHADE_ALWAYS_INLINE F4 splatAs(float x, F4) { return splat(x); }
EXSHADE_ALWAYS_INLINE float sqrt(float x) { return std::sqrt(x); }
EXSHADE_ALWAYS_INLINE float select(bool m, float a, float b) { return m ? a : b; }
EXSHADE_ALWAYS_INLINE float clamp(float x, float lo, float hi) { return x < lo ? lo : hi < x ? hi : x; }

} // namespace exshade::lanes
