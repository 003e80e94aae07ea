#include "dem_node/pair_kernel.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>

namespace gleb::dem {

namespace {

// Every model combination, each built for the three ISAs (dem_node/isa.hpp): the pair loop per
// disk kind (_p per-pair constants, _u all disks alike), the disk-beam kernel per candidate
// layout (_g gathered, _c consecutive disks).
#define GLEB_PAIR_RANGE(NAME, N, T, R, U) \
  GLEB_ISA_VARIANTS(int, NAME, (const PairArgs& a, int b, int e), (PairRange<N, T, R, U>(a, b, e)))
#define GLEB_PAIR_RANGES(NAME, N, T, R) \
  GLEB_PAIR_RANGE(NAME##_p, N, T, R, false) GLEB_PAIR_RANGE(NAME##_u, N, T, R, true)
GLEB_PAIR_RANGES(h_n_0, HertzNormal, NoTangential, false)
GLEB_PAIR_RANGES(h_n_1, HertzNormal, NoTangential, true)
GLEB_PAIR_RANGES(h_m_0, HertzNormal, MindlinTangential, false)
GLEB_PAIR_RANGES(h_m_1, HertzNormal, MindlinTangential, true)
GLEB_PAIR_RANGES(h_l_0, HertzNormal, LinearTangential, false)
GLEB_PAIR_RANGES(h_l_1, HertzNormal, LinearTangential, true)
GLEB_PAIR_RANGES(l_n_0, LinearNormal, NoTangential, false)
GLEB_PAIR_RANGES(l_n_1, LinearNormal, NoTangential, true)
GLEB_PAIR_RANGES(l_m_0, LinearNormal, MindlinTangential, false)
GLEB_PAIR_RANGES(l_m_1, LinearNormal, MindlinTangential, true)
GLEB_PAIR_RANGES(l_l_0, LinearNormal, LinearTangential, false)
GLEB_PAIR_RANGES(l_l_1, LinearNormal, LinearTangential, true)
#undef GLEB_PAIR_RANGES
#undef GLEB_PAIR_RANGE

#define GLEB_BEAM_RANGE(NAME, N, T, C) \
  GLEB_ISA_VARIANTS(int, NAME, (const BeamArgs& a, int m), (BeamRange<N, T, C>(a, m)))
#define GLEB_BEAM_RANGES(NAME, N, T) \
  GLEB_BEAM_RANGE(NAME##_g, N, T, false) GLEB_BEAM_RANGE(NAME##_c, N, T, true)
GLEB_BEAM_RANGES(beam_h_n, HertzNormal, NoTangential)
GLEB_BEAM_RANGES(beam_h_m, HertzNormal, MindlinTangential)
GLEB_BEAM_RANGES(beam_h_l, HertzNormal, LinearTangential)
GLEB_BEAM_RANGES(beam_l_n, LinearNormal, NoTangential)
GLEB_BEAM_RANGES(beam_l_m, LinearNormal, MindlinTangential)
GLEB_BEAM_RANGES(beam_l_l, LinearNormal, LinearTangential)
#undef GLEB_BEAM_RANGES
#undef GLEB_BEAM_RANGE

// Indices of a model combination in the tables below: [normal][tangential].
int NormalIndex(const std::string& normal) { return normal == "linear" ? 1 : 0; }
int TangentialIndex(const std::string& t) { return t == "mindlin" ? 1 : t == "linear" ? 2 : 0; }

#define GLEB_ISAS(NAME) \
  { NAME##_generic, NAME##_avx2, NAME##_avx512 }

}  // namespace

int DemIsa() {
  __builtin_cpu_init();
  int best = __builtin_cpu_supports("avx2") ? 1 : 0;
  if (best && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vl"))
    best = 2;
  const char* e = std::getenv("GLEB_DEM_ISA");
  if (e && std::strcmp(e, "generic") == 0) return 0;
  if (e && std::strcmp(e, "avx2") == 0) return std::min(best, 1);
  return best;
}

const char* PairRangeIsa() {
  static const char* names[3] = {"generic", "avx2", "avx512"};
  return names[DemIsa()];
}

PairRangeFn SelectPairRange(const std::string& normal, const std::string& tangential, bool roll,
                            bool uniform) {
#define GLEB_KINDS(NAME) \
  { GLEB_ISAS(NAME##_p), GLEB_ISAS(NAME##_u) }
  // Table: [normal][tangential][roll][uniform][isa].
  static const PairRangeFn table[2][3][2][2][3] = {{{GLEB_KINDS(h_n_0), GLEB_KINDS(h_n_1)},
                                                    {GLEB_KINDS(h_m_0), GLEB_KINDS(h_m_1)},
                                                    {GLEB_KINDS(h_l_0), GLEB_KINDS(h_l_1)}},
                                                   {{GLEB_KINDS(l_n_0), GLEB_KINDS(l_n_1)},
                                                    {GLEB_KINDS(l_m_0), GLEB_KINDS(l_m_1)},
                                                    {GLEB_KINDS(l_l_0), GLEB_KINDS(l_l_1)}}};
#undef GLEB_KINDS
  return table[NormalIndex(normal)][TangentialIndex(tangential)][roll ? 1 : 0][uniform ? 1 : 0]
              [DemIsa()];
}

BeamRangeFn SelectBeamRange(const std::string& normal, const std::string& tangential,
                            bool contiguous) {
#define GLEB_KINDS(NAME) \
  { GLEB_ISAS(NAME##_g), GLEB_ISAS(NAME##_c) }
  // Table: [normal][tangential][contiguous][isa].
  static const BeamRangeFn table[2][3][2][3] = {
      {GLEB_KINDS(beam_h_n), GLEB_KINDS(beam_h_m), GLEB_KINDS(beam_h_l)},
      {GLEB_KINDS(beam_l_n), GLEB_KINDS(beam_l_m), GLEB_KINDS(beam_l_l)}};
#undef GLEB_KINDS
  return table[NormalIndex(normal)][TangentialIndex(tangential)][contiguous ? 1 : 0][DemIsa()];
}
#undef GLEB_ISAS

BeamLaneFn SelectBeamLane(const std::string& normal, const std::string& tangential) {
  static const BeamLaneFn table[2][3] = {
      {&BeamLane<HertzNormal, NoTangential>, &BeamLane<HertzNormal, MindlinTangential>,
       &BeamLane<HertzNormal, LinearTangential>},
      {&BeamLane<LinearNormal, NoTangential>, &BeamLane<LinearNormal, MindlinTangential>,
       &BeamLane<LinearNormal, LinearTangential>}};
  return table[NormalIndex(normal)][TangentialIndex(tangential)];
}

}  // namespace gleb::dem
