#include "p3/fusion/estimator.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "p3/fusion/gnss_factor.h"

namespace p3::fusion {

const char* ToString(EpochStatus s) {
  switch (s) {
    case EpochStatus::kFused:
      return "fused";
    case EpochStatus::kGnssOnly:
      return "gnss_only";
    case EpochStatus::kLidarOnly:
      return "lidar_only";
    default:
      return "initializing";
  }
}

struct FusionEstimator::NodeInfo {
  bool has_fix = false;  // a fix that passed the gates (in the graph once initialised)
  bool gnss_in_graph = false;
  bool lidar_linked = false;  // LiDAR motion from the previous epoch
  Eigen::Vector3d fix_enu_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d fix_cov_enu_m2 = Eigen::Matrix3d::Identity();
  uint8_t mode = 0, raim = 0;
};

namespace {

constexpr double kTrackBehindEpochS = 5.0;  // LiDAR track kept behind the last epoch

// CPU time of this thread: the cost of an epoch whatever else the machine runs.
double NowMs() { return core::ThreadCpuMs(); }

// Square root information of a covariance already checked at the input (CheckGnss); the
// symmetrised eigen decomposition with floored eigenvalues if rounding made it indefinite,
// never an empty matrix.
Eigen::Matrix3d Sqrt3(const Eigen::Matrix3d& cov) {
  Eigen::MatrixXd S;
  if (SqrtInformation(cov, &S)) return S;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (cov + cov.transpose()));
  const Eigen::Vector3d lam = es.eigenvalues().cwiseMax(1e-6);
  return lam.cwiseSqrt().cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
}

// L with L L^T = cov (Cholesky; the floored eigen decomposition if rounding broke it).
Eigen::Matrix3d CovarianceRoot(const Eigen::Matrix3d& cov) {
  const Eigen::Matrix3d c = 0.5 * (cov + cov.transpose());
  Eigen::LLT<Eigen::Matrix3d> llt(c);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c);
  return es.eigenvectors() * es.eigenvalues().cwiseMax(1e-6).cwiseSqrt().asDiagonal();
}

}  // namespace

FusionEstimator::FusionEstimator(const FusionConfig& cfg) : cfg_(cfg), track_(cfg.track) {
  graph_ = std::make_unique<PoseGraph>(cfg_.graph);
  if (cfg_.enu_origin) enu_ = std::make_unique<core::EnuFrame>(*cfg_.enu_origin);
}

FusionEstimator::~FusionEstimator() = default;

std::optional<core::Llh> FusionEstimator::enu_origin() const {
  if (!enu_) return std::nullopt;
  return enu_->origin();
}

bool FusionEstimator::CheckGnss(const GnssInput& in, std::string* why) {
  auto refuse = [&](const char* counter, const std::string& text) {
    Count(counter);
    if (why) *why = text;
    return false;
  };
  if (!in.has_fix) return true;
  if (!in.pos_ecef_m.allFinite() || !in.cov_ecef_m2.allFinite()) {
    return refuse("gnss_nonfinite", "position or covariance not finite");
  }
  const double r = in.pos_ecef_m.norm();
  if (r < 6.0e6 || r > 8.0e6) return refuse("gnss_not_on_earth", "position not near the earth");
  Eigen::MatrixXd S;
  if (!SqrtInformation(in.cov_ecef_m2, &S)) {
    return refuse("gnss_cov_not_pd", "covariance not symmetric positive definite");
  }
  return true;
}

bool FusionEstimator::AddGnss(const GnssInput& in, double wall_s, std::string* why) {
  last_gnss_wall_s_ = wall_s;
  // While no LiDAR came yet its absence is counted from the first GNSS input (the SLAM's first
  // pose follows the first fix by its latency).
  if (last_lidar_wall_s_ < -1e299) last_lidar_wall_s_ = wall_s;
  if (!CheckGnss(in, why)) return false;
  if (last_gnss_t_ && !(*last_gnss_t_ < in.t)) {
    Count("gnss_out_of_order");
    if (why) *why = "epoch not after the previous one";
    return false;
  }
  if (last_epoch_ && !(*last_epoch_ < in.t)) {
    Count("gnss_late");
    if (why) *why = "epoch older than the newest fused epoch";
    return false;
  }
  last_gnss_t_ = in.t;
  pending_.push_back({in, wall_s});
  Count(in.has_fix ? "gnss_fixes" : "gnss_epochs_without_fix");
  return true;
}

bool FusionEstimator::AddLidar(const LidarRelative& in, double wall_s, std::string* why) {
  last_lidar_wall_s_ = wall_s;
  auto refuse = [&](const char* counter, const std::string& text) {
    Count(counter);
    if (why) *why = text;
    return false;
  };
  if (!in.T_prev_cur.t.allFinite() || !in.T_prev_cur.q.coeffs().allFinite() ||
      !in.cov.allFinite()) {
    return refuse("lidar_nonfinite", "pose or covariance not finite");
  }
  if (std::abs(in.T_prev_cur.q.norm() - 1) > 1e-3) {
    return refuse("lidar_bad_rotation", "orientation is not a unit quaternion");
  }
  Eigen::MatrixXd S;
  if (!SqrtInformation(in.cov, &S)) {
    return refuse("lidar_cov_not_pd", "covariance not symmetric positive definite");
  }
  if (!(in.t_prev < in.t_cur)) return refuse("lidar_bad_interval", "t_prev not before t_cur");
  const double dt = in.t_cur - in.t_prev;
  if (in.T_prev_cur.t.norm() > cfg_.max_speed_mps * dt + 0.5) {
    return refuse("lidar_jump",
                  "motion faster than " + std::to_string(cfg_.max_speed_mps) + " m/s");
  }
  if (!track_.empty() && !(track_.newest() < in.t_cur)) {
    return refuse("lidar_out_of_order", "scan not after the newest one");
  }
  LidarRelative r = in;
  r.T_prev_cur.q.normalize();
  // A restarted SLAM node (new map session): its motions start a new track segment.
  if (!track_.empty() && in.session != last_lidar_session_) Count("lidar_session_changes");
  last_lidar_session_ = in.session;
  track_.Add(r);
  Count("lidar_poses");
  return true;
}

std::vector<EpochEstimate> FusionEstimator::Poll(double wall_s) {
  std::vector<EpochEstimate> out;
  while (true) {
    if (!pending_.empty()) {
      const Pending& p = pending_.front();
      const bool lidar_there = !track_.empty() && !(track_.newest() < p.in.t);
      const bool waited = wall_s - p.arrival_wall_s > cfg_.lidar_wait_s;
      const bool lidar_absent = wall_s - last_lidar_wall_s_ > cfg_.lidar_timeout_s;
      if (!lidar_there && !waited && !lidar_absent) break;
      if (!lidar_there) Count(lidar_absent ? "epochs_lidar_absent" : "epochs_lidar_late");
      const GnssInput in = p.in;
      pending_.pop_front();
      if (auto e = ProcessEpoch(in.t, &in, !lidar_there)) out.push_back(*e);
      continue;
    }
    // No GNSS for a while: epochs at the nominal period from the LiDAR alone.
    if (last_epoch_ && !track_.empty() && wall_s - last_gnss_wall_s_ > cfg_.gnss_timeout_s) {
      const core::GpsTime t = *last_epoch_ + cfg_.nominal_period_s;
      if (!(track_.newest() < t)) {
        Count("epochs_from_lidar");
        if (auto e = ProcessEpoch(t, nullptr, false)) out.push_back(*e);
        continue;
      }
    }
    break;
  }
  return out;
}

std::vector<EpochEstimate> FusionEstimator::Flush() {
  std::vector<EpochEstimate> out;
  while (!pending_.empty()) {
    const GnssInput in = pending_.front().in;
    pending_.pop_front();
    if (auto e = ProcessEpoch(in.t, &in, true)) out.push_back(*e);
  }
  return out;
}

Matrix6d FusionEstimator::LidarFactorCov(const Pose& T, const Matrix6d& cov) const {
  Matrix6d C = cfg_.lidar_cov_scale * cov;
  const double d = T.t.norm();
  const double vt = std::pow(cfg_.lidar_drift_m_per_m * d, 2) + 1e-8;
  const double vr = std::pow(cfg_.lidar_drift_rad_per_m * d, 2) + 1e-10;
  for (int i = 0; i < 3; ++i) {
    C(i, i) += vt;
    C(i + 3, i + 3) += vr;
  }
  return C;
}

void FusionEstimator::DopplerCheck(const GnssInput& fix, const Pose* prev, const Pose& T_rel,
                                   double dt, Matrix6d* C_rel, Pose* guess) {
  if (!fix.has_velocity || !enu_) return;
  const Eigen::Vector3d v = enu_->R_enu_ecef() * fix.vel_ecef_mps;
  const bool consecutive =
      last_vel_t_ && last_epoch_ && std::abs(*last_vel_t_ - *last_epoch_) < 1e-3;
  const std::optional<Eigen::Vector3d> v_prev = consecutive ? last_vel_enu_ : std::nullopt;
  last_vel_enu_ = v;
  last_vel_t_ = fix.t;
  if (!prev || !v_prev || !initialized_ || cfg_.doppler_tol_m <= 0 || dt <= 0) return;
  const Pose T_nm = graph_->T_map_enu();  // x_map = T_nm * x_enu
  const Eigen::Vector3d d_gnss = 0.5 * (v + *v_prev) * dt;
  const Eigen::Vector3d d_lidar = T_nm.q.conjugate() * (prev->q * T_rel.t);
  // Step lengths, horizontal: a heading error (after a LiDAR gap) turns the step, a LiDAR
  // degenerate along the road shortens or stretches it; the Doppler's vertical is its weakest.
  const double len_gnss = d_gnss.head<2>().norm(), len_lidar = d_lidar.head<2>().norm();
  const double diff = len_gnss - len_lidar;
  if (std::abs(diff) <= cfg_.doppler_tol_m + cfg_.doppler_tol_frac * len_gnss) return;
  Count("lidar_doppler_disagree");
  // Along the LiDAR's own step (its forward axis when it reports no motion).
  const double n = T_rel.t.norm();
  const Eigen::Vector3d along = n > 1e-3 ? Eigen::Vector3d(T_rel.t / n) : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e_prev = diff * along;  // T_rel's translation frame
  C_rel->topLeftCorner<3, 3>() += 0.25 * e_prev * e_prev.transpose();
  guess->t += prev->q * e_prev;
}

bool FusionEstimator::GateFix(const GnssInput& fix, const Pose& guess, const Pose* T_rel,
                              const Matrix6d& C_rel, double dt, Eigen::Vector3d* p_enu,
                              Eigen::Matrix3d* cov_enu) {
  *p_enu = enu_->ToEnu(fix.pos_ecef_m);
  *cov_enu = gnss_variance_factor_ * cfg_.gnss_cov_scale * enu_->CovToEnu(fix.cov_ecef_m2) +
             cfg_.gnss_sigma_floor_m * cfg_.gnss_sigma_floor_m * Eigen::Matrix3d::Identity();
  bool jump = false, gated = false;
  if (initialized_ && has_last_estimate_) {
    // Prediction: the previous epoch's pose (its covariance in ENU) moved by the LiDAR motion
    // or the gap's random walk, then the lever arm.
    const Pose T_nm = graph_->T_map_enu();
    const Pose pred_pose = T_nm.Inverse() * guess;
    const Eigen::Vector3d pred = pred_pose * graph_->lever_arm();
    Matrix6d cov_pose = last_estimate_.cov_enu_lidar;
    if (T_rel) {
      cov_pose = ComposeCovariance(last_estimate_.T_enu_lidar, cov_pose, *T_rel,
                                   LidarFactorCov(*T_rel, C_rel));
    } else {
      const double st = cfg_.gap_sigma_mps * dt, sr = cfg_.gap_sigma_radps * dt;
      cov_pose.diagonal() +=
          (Vector6d() << Eigen::Vector3d::Constant(st * st), Eigen::Vector3d::Constant(sr * sr))
              .finished();
    }
    Eigen::Matrix<double, 3, 6> J;
    J << Eigen::Matrix3d::Identity(), -Hat<double>(Eigen::Vector3d(pred - pred_pose.t));
    // The whole fix covariance (bias included): the gate must not tighten on a bias estimate
    // that is itself uncertain.
    const Eigen::Vector3d nu = *p_enu - pred;
    const Eigen::Matrix3d& C_fix = *cov_enu;
    Eigen::Matrix3d S = C_fix + J * cov_pose * J.transpose();
    // A rotation this uncertain (after a gap) moves the prediction beyond the linearisation:
    // the motion may point anywhere.
    const double sigma_rot = std::sqrt(cov_pose.bottomRightCorner<3, 3>().diagonal().maxCoeff());
    if (T_rel && sigma_rot > 0.2) {
      const double reach = T_rel->t.norm() * std::min(2.0, 1.5 * sigma_rot);
      S += reach * reach * Eigen::Matrix3d::Identity();
    }
    jump = nu.norm() > cfg_.max_jump_m;
    gated = cfg_.gnss_gate_chi2 > 0 && nu.dot(S.ldlt().solve(nu)) > cfg_.gnss_gate_chi2;
    if (!jump && cfg_.gnss_adaptive_window > 0) {
      // The variance factor needs the innovation of the measurement model: the bias carried
      // forward, L phi z_last, predicted, and only its new part in the covariance.
      Eigen::Vector3d nu_m = nu;
      Eigen::Matrix3d C_m = C_fix;
      const double share = BiasShare();
      GraphNode* last = last_bias_node_ ? graph_->node(*last_bias_node_) : nullptr;
      if (share > 0 && last) {
        const double phi = std::exp(-(fix.t - last->t) / cfg_.gnss_bias_tau_s);
        nu_m -= CovarianceRoot(share * C_fix) * (phi * Eigen::Map<const Eigen::Vector3d>(last->z));
        C_m = (1 - share * phi * phi) * C_fix;
      }
      const Eigen::Matrix3d S_m = C_m + J * cov_pose * J.transpose();
      AdaptVarianceFactor(nu_m.dot(S_m.ldlt().solve(nu_m)));
    }
  } else if (last_fix_enu_) {
    const double limit = cfg_.max_jump_m + cfg_.max_speed_mps * (fix.t - *last_fix_t_);
    jump = (*p_enu - *last_fix_enu_).norm() > limit;
  }
  gate_reset_now_ = false;
  if (!jump && !gated) {
    consecutive_refusals_ = 0;
    return true;
  }
  ++consecutive_refusals_;
  if (gated && !jump && consecutive_refusals_ > cfg_.gate_reset_after) {
    Count("gnss_gate_reset");
    consecutive_refusals_ = 0;
    gate_reset_now_ = true;
    return true;
  }
  Count(jump ? "gnss_jump" : "gnss_gate");
  return false;
}

void FusionEstimator::AddGnssFactor(int64_t node, const core::GpsTime& t,
                                    const Eigen::Vector3d& p_enu, const Eigen::Matrix3d& cov_enu) {
  const double share = BiasShare();
  if (share <= 0) {
    graph_->AddGnss(node, p_enu, Sqrt3(cov_enu));
    return;
  }
  const Eigen::Matrix3d L = CovarianceRoot(share * cov_enu);
  graph_->AddGnssWithBias(node, p_enu, Sqrt3((1 - share) * cov_enu), L);
  GraphNode* prev = last_bias_node_ ? graph_->node(*last_bias_node_) : nullptr;
  if (prev) {
    graph_->AddBiasLink(prev->id, node, std::exp(-(t - prev->t) / cfg_.gnss_bias_tau_s));
  } else {
    graph_->AddBiasPrior(node);
  }
  last_bias_node_ = node;
}

double FusionEstimator::BiasShare() const {
  return cfg_.gnss_bias_tau_s > 0 ? std::clamp(cfg_.gnss_bias_share, 0.0, 0.99) : 0.0;
}

Matrix6d FusionEstimator::AnchorSqrtInfo() const {
  Vector6d s;
  s << Eigen::Vector3d::Constant(1 / cfg_.anchor_sigma_m),
      Eigen::Vector3d::Constant(1 / cfg_.anchor_sigma_rad);
  return s.asDiagonal();
}

// Innovation-based variance factor of the GNSS covariances: the median NIS of the recent
// fixes against the fused prediction should be that of chi2(3) (2.366); receivers' formal
// covariances are off by factors of 3-10 either way in cities (SPP optimistic, filtered PPP
// pessimistic). A bounded step per epoch keeps it from chasing single outliers.
void FusionEstimator::AdaptVarianceFactor(double nis) {
  if (cfg_.gnss_adaptive_window <= 0) return;
  recent_nis_.push_back(nis);
  while (static_cast<int>(recent_nis_.size()) > cfg_.gnss_adaptive_window) recent_nis_.pop_front();
  if (recent_nis_.size() < 10) return;
  std::vector<double> v(recent_nis_.begin(), recent_nis_.end());
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  const double ratio = v[v.size() / 2] / 2.366;
  gnss_variance_factor_ *= std::clamp(ratio, 0.9, 1.1);
  gnss_variance_factor_ = std::clamp(gnss_variance_factor_, cfg_.gnss_variance_factor_min,
                                     cfg_.gnss_variance_factor_max);
}

void FusionEstimator::Reset(const std::string& why) {
  Count("resets");
  graph_ = std::make_unique<PoseGraph>(cfg_.graph);
  info_.clear();
  initialized_ = false;
  init_reason_ = "reset: " + why;
  last_epoch_.reset();
  last_fix_enu_.reset();
  last_fix_t_.reset();
  has_last_estimate_ = false;
  consecutive_refusals_ = 0;
  last_bias_node_.reset();
  last_vel_enu_.reset();
  last_vel_t_.reset();
  if (!cfg_.enu_origin) enu_.reset();
}

std::optional<EpochEstimate> FusionEstimator::ProcessEpoch(const core::GpsTime& t,
                                                           const GnssInput* gin, bool force) {
  (void)force;
  const double t0 = NowMs();
  const bool has_fix = gin && gin->has_fix;
  // GNSS far away for twice the gate-reset count: the state is what is wrong; start again.
  if (has_fix && consecutive_refusals_ >= 2 * cfg_.gate_reset_after + 1) {
    Reset("GNSS consistently far from the fused state");
  }
  Pose T_rel;
  Matrix6d C_rel = Matrix6d::Zero();
  bool linked = false;
  double dt = 1.0;
  if (last_epoch_) {
    dt = t - *last_epoch_;
    const Coverage c = track_.Motion(*last_epoch_, t, true, &T_rel, &C_rel);
    linked = c == Coverage::kCovered || c == Coverage::kExtrapolated;
    if (c == Coverage::kExtrapolated) Count("lidar_extrapolated");
  }
  if (!has_fix && (!linked || !last_epoch_)) {
    Count("epochs_without_input");
    return std::nullopt;
  }
  if (has_fix && !enu_) {
    enu_ = std::make_unique<core::EnuFrame>(core::EcefToLlh(gin->pos_ecef_m));
  }
  GraphNode* prev = graph_->newest();
  Pose guess;
  if (prev) {
    guess = linked ? prev->pose() * T_rel : prev->pose();
  } else {
    int segment = 0;
    if (!track_.PoseAt(t, &guess, &segment)) guess = Pose();
  }
  if (has_fix) {
    const Pose prev_pose = prev ? prev->pose() : Pose();
    DopplerCheck(*gin, linked && prev ? &prev_pose : nullptr, T_rel, dt, &C_rel, &guess);
  }
  Eigen::Vector3d p_enu;
  Eigen::Matrix3d cov_enu;
  const bool use_fix =
      has_fix && GateFix(*gin, guess, linked ? &T_rel : nullptr, C_rel, dt, &p_enu, &cov_enu);
  const bool break_link =
      use_fix && initialized_ && linked && gate_reset_now_ && cfg_.break_lidar_on_gate_reset;
  if (break_link) Count("lidar_link_broken");
  if (use_fix && initialized_ && (!linked || break_link)) {  // a gap: put the guess on the fix
    const Pose T_nm = graph_->T_map_enu();
    guess.t = T_nm.q * p_enu + T_nm.t - guess.q * graph_->lever_arm();
  }
  if (!use_fix && !linked) {
    Count("epochs_without_input");
    return std::nullopt;
  }
  const int64_t id = graph_->AddNode(t, guess);
  NodeInfo& ni = info_[id];
  if (gin) {
    ni.mode = gin->mode;
    ni.raim = gin->raim_status;
  }
  if (!prev) {
    graph_->AddAnchor(id, guess, AnchorSqrtInfo());
  } else {
    Eigen::MatrixXd S;
    if (linked && !break_link && SqrtInformation(LidarFactorCov(T_rel, C_rel), &S)) {
      graph_->AddRelative(prev->id, id, T_rel, S);
    } else {
      // Up in the map frame: from T_map_enu once known, else the LiDAR's own z axis.
      const Eigen::Vector3d up =
          initialized_ ? Eigen::Vector3d(graph_->T_map_enu().q * Eigen::Vector3d::UnitZ())
                       : Eigen::Vector3d(prev->pose().q * Eigen::Vector3d::UnitZ());
      const double gap_dt = std::max(dt, 0.1);
      graph_->AddMotionPrior(prev->id, id, cfg_.gap_sigma_mps * gap_dt,
                             cfg_.gap_sigma_radps * gap_dt, cfg_.gap_tilt_sigma_radps * gap_dt, up);
      linked = false;
    }
  }
  ni.lidar_linked = linked;
  if (use_fix) {
    ni.has_fix = true;
    ni.fix_enu_m = p_enu;
    ni.fix_cov_enu_m2 = cov_enu;
    last_fix_enu_ = p_enu;
    last_fix_t_ = t;
    if (initialized_) {
      AddGnssFactor(id, t, p_enu, cov_enu);
      ni.gnss_in_graph = true;
    }
  }
  last_epoch_ = t;
  // Later epochs need the motion from this one on only: the track stays a few seconds long
  // (bounded memory at any rate; TrackConfig::keep_s is the bound without GNSS epochs).
  track_.PruneBefore(t + (-kTrackBehindEpochS));
  if (!initialized_) {
    TryInitialize();
    if (!initialized_) {
      while (static_cast<int>(graph_->nodes().size()) > cfg_.max_nodes_uninitialised) {
        info_.erase(graph_->nodes().front()->id);
        graph_->DropOldest();
        GraphNode* first = graph_->nodes().front().get();
        graph_->AddAnchor(first->id, first->pose(), AnchorSqrtInfo());
      }
      if (!use_fix) return std::nullopt;
      AverageWhileInitializing(&p_enu, &cov_enu);
      EpochEstimate e;
      e.t = t;
      e.status = EpochStatus::kInitializing;
      e.antenna_enu_m = p_enu;
      e.antenna_cov_enu_m2 = cov_enu;
      e.antenna_ecef_m = enu_->ToEcef(p_enu);
      e.antenna_cov_ecef_m2 = enu_->CovToEcef(cov_enu);
      e.lidar_ecef_m = e.antenna_ecef_m;
      e.lidar_cov_ecef_m2 = e.antenna_cov_ecef_m2;
      e.T_enu_lidar.t = p_enu;
      e.cov_enu_lidar.topLeftCorner<3, 3>() = cov_enu;
      e.cov_enu_lidar.bottomRightCorner<3, 3>() = 10 * Eigen::Matrix3d::Identity();
      e.gnss_used = true;
      e.gnss_mode = ni.mode;
      e.gnss_raim_status = ni.raim;
      e.solve_ms = NowMs() - t0;
      return e;
    }
  } else if (!cfg_.batch || cfg_.max_iterations > 0) {
    const SolveReport rep = graph_->Solve(cfg_.max_iterations);
    if (!rep.ok) Count("solve_failed");
  }
  if (!cfg_.batch) Marginalize();
  if (cfg_.batch && cfg_.max_iterations <= 0) return std::nullopt;  // offline: Smoothed()
  const PoseGraph::Marginals m = graph_->ComputeMarginals();
  if (!m.ok()) Count("covariance_singular");
  EpochEstimate e = Estimate(id, m, true);
  e.solve_ms = NowMs() - t0;
  last_estimate_ = e;
  has_last_estimate_ = true;
  return e;
}

void FusionEstimator::TryInitialize() {
  // Pairs from the run of LiDAR-linked epochs that ends at the newest one: epochs before it
  // (GNSS without LiDAR, another SLAM segment) have no map position to pair with.
  const auto& nodes = graph_->nodes();
  size_t first = nodes.size() - 1;
  while (first > 0 && info_[nodes[first]->id].lidar_linked) --first;
  std::vector<InitPair> pairs;
  for (size_t k = first; k < nodes.size(); ++k) {
    const NodeInfo& ni = info_[nodes[k]->id];
    if (!ni.has_fix) continue;
    const Pose T = nodes[k]->pose();
    InitPair p;
    p.antenna_map_m = T.q * cfg_.lever_arm_m + T.t;
    p.fix_enu_m = ni.fix_enu_m;
    p.weight = 2.0 / (ni.fix_cov_enu_m2(0, 0) + ni.fix_cov_enu_m2(1, 1));
    pairs.push_back(p);
  }
  const InitResult r = InitializeMapToEnu(pairs, cfg_.init);
  if (!r.ok) {
    init_reason_ = r.reason;
    return;
  }
  // The epochs before the run leave the graph (their estimates were GNSS fixes); the run's
  // first epoch anchors the map frame.
  if (first > 0) {
    for (size_t k = 0; k < first; ++k) {
      info_.erase(graph_->nodes().front()->id);
      graph_->DropOldest();
    }
    GraphNode* anchor = graph_->nodes().front().get();
    graph_->AddAnchor(anchor->id, anchor->pose(), AnchorSqrtInfo());
    Count("epochs_dropped_at_init");
  }
  graph_->set_T_map_enu(r.T_map_enu);
  graph_->set_lever_arm(cfg_.lever_arm_m);
  graph_->AddLeverPrior(cfg_.lever_arm_m,
                        Eigen::Matrix3d::Identity() / std::max(cfg_.lever_arm_sigma_m, 1e-6));
  graph_->AddTiltPrior(r.T_map_enu.q, cfg_.tilt_sigma_rad);
  for (const auto& n : graph_->nodes()) {
    NodeInfo& ni = info_[n->id];
    if (!ni.has_fix || ni.gnss_in_graph) continue;
    AddGnssFactor(n->id, n->t, ni.fix_enu_m, ni.fix_cov_enu_m2);
    ni.gnss_in_graph = true;
  }
  const SolveReport rep = graph_->Solve(std::max(cfg_.max_iterations, 30));
  if (!rep.ok) Count("solve_failed");
  initialized_ = true;
  init_reason_.clear();
  Count("initialized");
}

void FusionEstimator::AverageWhileInitializing(Eigen::Vector3d* p_enu,
                                               Eigen::Matrix3d* cov_enu) const {
  const auto& nodes = graph_->nodes();
  if (cfg_.init_average_radius_m <= 0 || nodes.empty()) return;
  auto antenna_map = [&](const GraphNode& n) {
    const Pose T = n.pose();
    return Eigen::Vector3d(T.q * cfg_.lever_arm_m + T.t);
  };
  const Eigen::Vector3d here = antenna_map(*nodes.back());
  double sw = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_cov = Eigen::Matrix3d::Zero();
  int used = 0;
  // Back along the run of LiDAR-linked epochs that ends at the newest one.
  for (size_t k = nodes.size(); k-- > 0;) {
    const NodeInfo& ni = info_.at(nodes[k]->id);
    if (ni.has_fix && (antenna_map(*nodes[k]) - here).norm() <= cfg_.init_average_radius_m) {
      const double w = 1.0 / ni.fix_cov_enu_m2.trace();
      sw += w;
      sum += w * ni.fix_enu_m;
      sum_cov += w * w * ni.fix_cov_enu_m2;
      ++used;
    }
    if (!ni.lidar_linked) break;  // the epoch before it is not linked to this run
  }
  if (used < 2) return;
  const double share = BiasShare();  // the bias part does not average out
  *p_enu = sum / sw;
  *cov_enu = share * *cov_enu + (1 - share) * sum_cov / (sw * sw);
}

void FusionEstimator::Marginalize() {
  while (static_cast<int>(graph_->nodes().size()) > std::max(cfg_.window, 2)) {
    const int64_t id = graph_->nodes().front()->id;
    std::string why;
    if (!graph_->MarginalizeOldest(&why)) break;
    if (!why.empty()) Count("marginal_info_lost");
    info_.erase(id);
  }
}

EpochEstimate FusionEstimator::Estimate(int64_t id, const PoseGraph::Marginals& m,
                                        bool causal) const {
  GraphNode* n = graph_->node(id);
  const NodeInfo& ni = info_.at(id);
  EpochEstimate e;
  e.t = n->t;
  e.causal = causal;
  e.gnss_used = ni.gnss_in_graph;
  e.lidar_used = ni.lidar_linked;
  e.gnss_mode = ni.mode;
  e.gnss_raim_status = ni.raim;
  e.status = ni.gnss_in_graph ? (ni.lidar_linked ? EpochStatus::kFused : EpochStatus::kGnssOnly)
                              : EpochStatus::kLidarOnly;
  const Pose T_nm = graph_->T_map_enu();
  const Pose T_ml = n->pose();
  e.T_map_enu = T_nm;
  e.lever_arm_m = graph_->lever_arm();
  e.T_enu_lidar = T_nm.Inverse() * T_ml;
  const double* params[5] = {graph_->q_nm(), graph_->t_nm(), n->q, n->p, graph_->lever()};
  Eigen::Matrix<double, 3, 15> Ja;
  e.antenna_enu_m = GnssFactor::Predict(params, &Ja);
  Eigen::MatrixXd S;
  if (m.Joint({params[0], params[1], params[2], params[3], params[4]}, &S)) {
    e.antenna_cov_enu_m2 = Ja * S * Ja.transpose();
    const Eigen::Matrix3d R_mn = T_nm.q.conjugate().toRotationMatrix();
    Eigen::Matrix<double, 6, 15> Jp = Eigen::Matrix<double, 6, 15>::Zero();
    Jp.block<3, 3>(0, 0) = R_mn * Hat<double>(Eigen::Vector3d(T_ml.t - T_nm.t));
    Jp.block<3, 3>(0, 3) = -R_mn;
    Jp.block<3, 3>(0, 9) = R_mn;
    Jp.block<3, 3>(3, 0) = -R_mn;
    Jp.block<3, 3>(3, 6) = R_mn;
    e.cov_enu_lidar = Jp * S * Jp.transpose();
    // T_map_enu in the PoseWithCov layout: translation first, then rotation.
    e.cov_T_map_enu.topLeftCorner<3, 3>() = S.block<3, 3>(3, 3);
    e.cov_T_map_enu.topRightCorner<3, 3>() = S.block<3, 3>(3, 0);
    e.cov_T_map_enu.bottomLeftCorner<3, 3>() = S.block<3, 3>(0, 3);
    e.cov_T_map_enu.bottomRightCorner<3, 3>() = S.block<3, 3>(0, 0);
    e.lever_arm_cov_m2 = S.block<3, 3>(12, 12);
  } else if (has_last_estimate_) {
    // No marginals (a singular information matrix): the previous epoch's covariances, never
    // zeros, which would claim a perfectly known state (counted as covariance_singular).
    e.antenna_cov_enu_m2 = last_estimate_.antenna_cov_enu_m2;
    e.cov_enu_lidar = last_estimate_.cov_enu_lidar;
    e.cov_T_map_enu = last_estimate_.cov_T_map_enu;
    e.lever_arm_cov_m2 = last_estimate_.lever_arm_cov_m2;
  } else if (ni.has_fix) {
    e.antenna_cov_enu_m2 = ni.fix_cov_enu_m2;
    e.cov_enu_lidar.topLeftCorner<3, 3>() = ni.fix_cov_enu_m2;
    e.cov_enu_lidar.bottomRightCorner<3, 3>() = 10 * Eigen::Matrix3d::Identity();
  }
  e.antenna_ecef_m = enu_->ToEcef(e.antenna_enu_m);
  e.antenna_cov_ecef_m2 = enu_->CovToEcef(e.antenna_cov_enu_m2);
  e.lidar_ecef_m = enu_->ToEcef(e.T_enu_lidar.t);
  e.lidar_cov_ecef_m2 = enu_->CovToEcef(e.cov_enu_lidar.topLeftCorner<3, 3>());
  e.gnss_factors = graph_->CountFactors(FactorKind::kGnss);
  e.lidar_factors = graph_->CountFactors(FactorKind::kLidar);
  e.final_cost = graph_->Cost();
  e.gnss_variance_factor = gnss_variance_factor_;
  return e;
}

std::vector<EpochEstimate> FusionEstimator::Smoothed() {
  std::vector<EpochEstimate> out;
  if (!initialized_) return out;
  const SolveReport rep = graph_->Solve(cfg_.batch ? cfg_.batch_final_iterations : 5);
  if (!rep.ok) Count("solve_failed");
  const PoseGraph::Marginals m = graph_->ComputeMarginals();
  if (!m.ok()) Count("covariance_singular");
  for (const auto& n : graph_->nodes()) out.push_back(Estimate(n->id, m, false));
  return out;
}

}  // namespace p3::fusion
