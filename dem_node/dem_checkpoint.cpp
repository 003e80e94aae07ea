/// DemSystem::Save / Load and NeighborList::Save / Load (common/checkpoint.hpp): the state
/// between two windows, per slot, with the thread blocks it is laid out in. The constants the
/// constructor derives from the scene (radii, masses, law constants per slot) are rebuilt by
/// the constructor and moved to the saved blocks by SetBlocks, as Rebalance would move them.
#include "common/checkpoint.hpp"
#include "dem_node/dem.hpp"
#include "dem_node/dem_work.hpp"

namespace gleb::dem {

namespace {

void PutVec(ckpt::Writer& w, const std::string& name, const Eigen::VectorXd& v) {
  w.Put(name, v.data(), static_cast<size_t>(v.size()));
}

void GetVec(ckpt::Reader& r, const std::string& name, Eigen::VectorXd* v) {
  std::vector<double> t;
  r.Vec(name, &t);
  *v = Eigen::Map<const Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()));
}

}  // namespace

void NeighborList::Save(ckpt::Writer& w) const {
  w.Vec("nl.start", start_);
  w.Vec("nl.i", i_);
  w.Vec("nl.j", j_);
  w.Vec("nl.hist", hist_);
  w.Vec("nl.rsum", rsum_);
  w.Vec("nl.xlim", xlim_);
  w.Vec("nl.k0", k0_);
  w.Vec("nl.rstar", rstar_);
  w.Vec("nl.mstar", mstar_);
  w.Vec("nl.eog", eog_);
  w.Vec("nl.tstart", tstart_);
  w.Vec("nl.tpair", tpair_);
  w.Scalar("nl.np", np_);
  w.Vec("nl.x0", x0_);
  w.Vec("nl.y0", y0_);
  w.Scalar("nl.skin", skin_);
  w.Scalar("nl.builds", builds_);
}

void NeighborList::Load(ckpt::Reader& r) {
  r.Vec("nl.start", &start_);
  r.Vec("nl.i", &i_);
  r.Vec("nl.j", &j_);
  r.Vec("nl.hist", &hist_);
  r.Vec("nl.rsum", &rsum_);
  r.Vec("nl.xlim", &xlim_);
  r.Vec("nl.k0", &k0_);
  r.Vec("nl.rstar", &rstar_);
  r.Vec("nl.mstar", &mstar_);
  r.Vec("nl.eog", &eog_);
  r.Vec("nl.tstart", &tstart_);
  r.Vec("nl.tpair", &tpair_);
  np_ = r.Scalar<int>("nl.np");
  r.Vec("nl.x0", &x0_);
  r.Vec("nl.y0", &y0_);
  skin_ = r.Scalar<double>("nl.skin");
  builds_ = r.Scalar<int64_t>("nl.builds");
}

void DemSystem::Save(ckpt::Writer& w) const {
  w.Scalar("dem.disks", n_);
  w.Scalar("dem.threads", sched_.threads());
  w.Vec("dem.part", sched_.layout().part());
  for (int d = 0; d < 3; ++d) {
    for (int k = 0; k < 6; ++k) w.Vec("dem.q" + std::to_string(d) + std::to_string(k), q_[d][k]);
    w.Vec("dem.f" + std::to_string(d), f_[d]);
    w.Vec("dem.wall_hist" + std::to_string(d), wall_hist_[d]);
    w.Vec("dem.wall_cand" + std::to_string(d), wall_cand_[d]);
  }
  w.Vec("dem.fn_sum", fn_sum_);
  w.Vec("dem.pfx", pfx_);
  w.Vec("dem.pfy", pfy_);
  w.Vec("dem.pft", pft_);
  w.Vec("dem.pfn", pfn_);
  nl_.Save(w);
  w.Vec("dem.wall_force", wall_force_);
  w.Vec("dem.beam_hist", beam_hist_);
  w.Vec("dem.in_contact", in_contact_);
  w.Vec("dem.beam_touch", beam_touch_);
  // The last step's disk-beam candidates and contacts (Contacts() reads them).
  for (auto* v : {&bc_.idx, &bc_.el, &bc_.fb, &bc_.on}) w.Vec("dem.bc.i", *v);
  for (auto* v : {&bc_.s, &bc_.d2, &bc_.dx, &bc_.dy, &bc_.w, &bc_.fx, &bc_.fy, &bc_.ft, &bc_.fn,
                  &bc_.xi, &bc_.nx, &bc_.ny, &bc_.ld[0], &bc_.ld[1], &bc_.ld[2], &bc_.ld[3]})
    w.Vec("dem.bc.d", *v);
  w.Vec("dem.bc.points", bc_.points);
  for (int id = 0; id < sched_.threads(); ++id) {
    w.Scalar("dem.work.cand", work_[id].cand);
    w.Scalar("dem.work.base", work_[id].base);
  }
  w.Scalar("dem.react", react_);
  w.Scalar("dem.impulse", impulse_);
  PutVec(w, "dem.mr_load", mr_load_);
  w.Scalar("dem.mr_su", mr_su_);
  w.Scalar("dem.mr_sv", mr_sv_);
  w.Scalar("dem.banded", static_cast<int>(banded_ != nullptr));
  if (banded_) PutVec(w, "dem.banded.warm", banded_->warm_start());
  w.Scalar("dem.ke_check", ke_check_);
  w.Scalar("dem.steps", steps_);
  w.Scalar("dem.drive_work", drive_work_);
}

void DemSystem::Load(ckpt::Reader& r) {
  const auto same = [&](const char* what, int have, int want) {
    if (have != want)
      throw std::runtime_error("checkpoint " + r.path() + ": " + what + " " + std::to_string(have) +
                               ", this run has " + std::to_string(want));
  };
  same("disks", r.Scalar<int>("dem.disks"), n_);
  same("DEM threads", r.Scalar<int>("dem.threads"), sched_.threads());
  std::vector<int> part;
  r.Vec("dem.part", &part);
  SetBlocks(part);  // the constants to the saved blocks
  for (int d = 0; d < 3; ++d) {
    for (int k = 0; k < 6; ++k) r.Vec("dem.q" + std::to_string(d) + std::to_string(k), &q_[d][k]);
    r.Vec("dem.f" + std::to_string(d), &f_[d]);
    r.Vec("dem.wall_hist" + std::to_string(d), &wall_hist_[d]);
    r.Vec("dem.wall_cand" + std::to_string(d), &wall_cand_[d]);
  }
  r.Vec("dem.fn_sum", &fn_sum_);
  r.Vec("dem.pfx", &pfx_);
  r.Vec("dem.pfy", &pfy_);
  r.Vec("dem.pft", &pft_);
  r.Vec("dem.pfn", &pfn_);
  nl_.Load(r);
  r.Vec("dem.wall_force", &wall_force_);
  r.Vec("dem.beam_hist", &beam_hist_);
  r.Vec("dem.in_contact", &in_contact_);
  r.Vec("dem.beam_touch", &beam_touch_);
  for (auto* v : {&bc_.idx, &bc_.el, &bc_.fb, &bc_.on}) r.Vec("dem.bc.i", v);
  for (auto* v : {&bc_.s, &bc_.d2, &bc_.dx, &bc_.dy, &bc_.w, &bc_.fx, &bc_.fy, &bc_.ft, &bc_.fn,
                  &bc_.xi, &bc_.nx, &bc_.ny, &bc_.ld[0], &bc_.ld[1], &bc_.ld[2], &bc_.ld[3]})
    r.Vec("dem.bc.d", v);
  r.Vec("dem.bc.points", &bc_.points);
  for (int id = 0; id < sched_.threads(); ++id) {
    work_[id].cand = r.Scalar<int>("dem.work.cand");
    work_[id].base = r.Scalar<int>("dem.work.base");
  }
  react_ = r.Scalar<Reactions>("dem.react");
  impulse_ = r.Scalar<Reactions>("dem.impulse");
  GetVec(r, "dem.mr_load", &mr_load_);
  mr_su_ = r.Scalar<double>("dem.mr_su");
  mr_sv_ = r.Scalar<double>("dem.mr_sv");
  const bool banded = r.Scalar<int>("dem.banded") != 0;
  if (banded != (banded_ != nullptr))
    throw std::runtime_error("checkpoint " + r.path() +
                             ": the compliance of the beam differs from the saved run's (banded "
                             "solve " +
                             (banded ? "on" : "off") + " there)");
  if (banded_) GetVec(r, "dem.banded.warm", &banded_->warm_start());
  ke_check_ = r.Scalar<double>("dem.ke_check");
  steps_ = r.Scalar<int64_t>("dem.steps");
  drive_work_ = r.Scalar<double>("dem.drive_work");
  ext_stale_ = true;
}

}  // namespace gleb::dem
