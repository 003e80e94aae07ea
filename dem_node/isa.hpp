#pragma once
/// The DEM kernels are each built for generic x86-64, AVX2 and AVX-512 (the same inlined body
/// compiled three times, in files without FMA contraction, so every build gives the same
/// numbers) and the best the CPU has is picked at start.

namespace gleb::dem {

/// The instruction set the DEM kernels use: 0 generic x86-64, 1 AVX2, 2 AVX-512 (the best the
/// CPU has, or lower if GLEB_DEM_ISA = generic | avx2 says so).
int DemIsa();

/// The variant of a kernel for DemIsa().
template <class F>
F PickIsa(F generic, F avx2, F avx512) {
  const int isa = DemIsa();
  return isa == 2 ? avx512 : isa == 1 ? avx2 : generic;
}

}  // namespace gleb::dem

/// Defines NAME_generic, NAME_avx2 and NAME_avx512, each `RET NAME_x PARAMS { return CALL; }`
/// with CALL (an always_inline function) compiled for that instruction set.
#define GLEB_ISA_VARIANTS(RET, NAME, PARAMS, CALL)                        \
  RET NAME##_generic PARAMS { return CALL; }                              \
  __attribute__((target("avx2"))) RET NAME##_avx2 PARAMS { return CALL; } \
  __attribute__((target("avx512f,avx512dq,avx512vl"))) RET NAME##_avx512 PARAMS { return CALL; }
