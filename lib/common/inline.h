// exshade/common/inline.h — forcing and forbidding inlining, for hot loops (GCC and clang; a no-op
// elsewhere).
#pragma once

#if defined(__GNUC__)
#define EXSHADE_ALWAYS_INLINE inline __attribute__((always_inline))
#define EXSHADE_NOINLINE __attribute__((noinline))
#define EXSHADE_ALWAYS_INLINE_LAMBDA __attribute__((always_inline)) ///< after a lambda's parameters
#else
#define EXSHADE_ALWAYS_INLINE inline
#define EXSHADE_NOINLINE
#define EXSHADE_ALWAYS_INLINE_LAMBDA
#endif
