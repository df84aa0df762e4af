#include "p3/fusion/pose_graph.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

#include "p3/fusion/gnss_bias.h"
#include "p3/fusion/gnss_factor.h"
#include "p3/fusion/lidar_factor.h"
#include "p3/fusion/prior_factors.h"

namespace p3::fusion {

bool ParseRobustLoss(const std::string& s, RobustLoss* out) {
  if (s == "none")
    *out = RobustLoss::kNone;
  else if (s == "huber")
    *out = RobustLoss::kHuber;
  else if (s == "cauchy")
    *out = RobustLoss::kCauchy;
  else
    return false;
  return true;
}

const char* ToString(RobustLoss l) {
  switch (l) {
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
    default:
      return "none";
  }
}

Pose GraphNode::pose() const {
  Pose T;
  T.q = Eigen::Map<const Eigen::Quaterniond>(q);
  T.t = Eigen::Map<const Eigen::Vector3d>(p);
  return T;
}

void GraphNode::set_pose(const Pose& T) {
  Eigen::Map<Eigen::Quaterniond> map_q(q);
  map_q = T.q.normalized();
  Eigen::Map<Eigen::Vector3d> map_p(p);
  map_p = T.t;
}

struct PoseGraph::Record {
  std::shared_ptr<const Factor> factor;
  std::unique_ptr<ceres::CostFunction> cost;  // FactorCost, or the autodiff residual
  std::vector<double*> blocks;
  std::vector<int64_t> nodes;
  FactorKind kind;
  bool robust;
};

PoseGraph::PoseGraph(const GraphConfig& cfg) : cfg_(cfg) {}
PoseGraph::~PoseGraph() = default;

Pose PoseGraph::T_map_enu() const {
  Pose T;
  T.q = Eigen::Map<const Eigen::Quaterniond>(q_nm_);
  T.t = Eigen::Map<const Eigen::Vector3d>(t_nm_);
  return T;
}

void PoseGraph::set_T_map_enu(const Pose& T) {
  Eigen::Map<Eigen::Quaterniond> map_q_nm(q_nm_);
  map_q_nm = T.q.normalized();
  Eigen::Map<Eigen::Vector3d> map_t_nm(t_nm_);
  map_t_nm = T.t;
}

void PoseGraph::set_lever_arm(const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) lever_[i] = v[i];
}

int64_t PoseGraph::AddNode(const core::GpsTime& t, const Pose& T_map_lidar) {
  auto n = std::make_unique<GraphNode>();
  n->id = next_id_++;
  n->t = t;
  n->set_pose(T_map_lidar);
  nodes_.push_back(std::move(n));
  return nodes_.back()->id;
}

GraphNode* PoseGraph::node(int64_t id) {
  for (auto& n : nodes_) {
    if (n->id == id) return n.get();
  }
  return nullptr;
}

void PoseGraph::Add(std::shared_ptr<const Factor> f, std::vector<double*> blocks,
                    std::vector<int64_t> nodes, FactorKind kind, bool robust,
                    std::unique_ptr<ceres::CostFunction> autodiff) {
  auto r = std::make_unique<Record>();
  r->cost = autodiff ? std::move(autodiff) : std::make_unique<FactorCost>(f);
  r->factor = std::move(f);
  r->blocks = std::move(blocks);
  r->nodes = std::move(nodes);
  r->kind = kind;
  r->robust = robust;
  factors_.push_back(std::move(r));
}

void PoseGraph::AddGnss(int64_t id, const Eigen::Vector3d& p_enu_m,
                        const Eigen::Matrix3d& sqrt_info) {
  GraphNode* n = node(id);
  if (!n) return;
  std::unique_ptr<ceres::CostFunction> ad;
  if (cfg_.autodiff) {
    ad.reset(new ceres::AutoDiffCostFunction<GnssResidual, 3, 4, 3, 4, 3, 3>(
        new GnssResidual{p_enu_m, sqrt_info}));
  }
  Add(std::make_shared<GnssFactor>(p_enu_m, sqrt_info), {q_nm_, t_nm_, n->q, n->p, lever_}, {id},
      FactorKind::kGnss, cfg_.robust != RobustLoss::kNone, std::move(ad));
}

void PoseGraph::AddGnssWithBias(int64_t id, const Eigen::Vector3d& p_enu_m,
                                const Eigen::Matrix3d& sqrt_info_white,
                                const Eigen::Matrix3d& bias_map) {
  GraphNode* n = node(id);
  if (!n) return;
  std::unique_ptr<ceres::CostFunction> ad;
  if (cfg_.autodiff) {
    ad.reset(new ceres::AutoDiffCostFunction<GnssBiasedResidual, 3, 4, 3, 4, 3, 3, 3>(
        new GnssBiasedResidual{p_enu_m, sqrt_info_white, bias_map}));
  }
  Add(std::make_shared<GnssBiasedFactor>(p_enu_m, sqrt_info_white, bias_map),
      {q_nm_, t_nm_, n->q, n->p, lever_, n->z}, {id}, FactorKind::kGnss,
      cfg_.robust != RobustLoss::kNone, std::move(ad));
}

void PoseGraph::AddBiasPrior(int64_t id) {
  GraphNode* n = node(id);
  if (!n) return;
  Add(std::make_shared<VectorPriorFactor>(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity()),
      {n->z}, {id}, FactorKind::kBias, false);
}

void PoseGraph::AddBiasLink(int64_t i, int64_t j, double phi) {
  GraphNode* a = node(i);
  GraphNode* b = node(j);
  if (!a || !b) return;
  Add(std::make_shared<GaussMarkovFactor>(phi), {a->z, b->z}, {i, j}, FactorKind::kBias, false);
}

void PoseGraph::AddMotionPrior(int64_t i, int64_t j, double sigma_t_m, double sigma_yaw_rad,
                               double sigma_tilt_rad, const Eigen::Vector3d& up_map) {
  GraphNode* a = node(i);
  GraphNode* b = node(j);
  if (!a || !b) return;
  Add(std::make_shared<MotionPriorFactor>(sigma_t_m, sigma_yaw_rad, sigma_tilt_rad, up_map),
      {a->q, a->p, b->q, b->p}, {i, j}, FactorKind::kMotion, false);
}

void PoseGraph::AddRelative(int64_t i, int64_t j, const Pose& T_ij, const Matrix6d& sqrt_info) {
  GraphNode* a = node(i);
  GraphNode* b = node(j);
  if (!a || !b) return;
  std::unique_ptr<ceres::CostFunction> ad;
  if (cfg_.autodiff) {
    ad.reset(new ceres::AutoDiffCostFunction<LidarResidual, 6, 4, 3, 4, 3>(
        new LidarResidual{T_ij, sqrt_info}));
  }
  Add(std::make_shared<LidarFactor>(T_ij, sqrt_info), {a->q, a->p, b->q, b->p}, {i, j},
      FactorKind::kLidar, false, std::move(ad));
}

void PoseGraph::AddAnchor(int64_t id, const Pose& T0, const Matrix6d& sqrt_info) {
  GraphNode* n = node(id);
  if (!n) return;
  Add(std::make_shared<PosePriorFactor>(T0, sqrt_info), {n->q, n->p}, {id}, FactorKind::kAnchor,
      false);
}

void PoseGraph::AddLeverPrior(const Eigen::Vector3d& v0, const Eigen::Matrix3d& sqrt_info) {
  Add(std::make_shared<VectorPriorFactor>(v0, sqrt_info), {lever_}, {}, FactorKind::kLever, false);
}

void PoseGraph::AddTiltPrior(const Eigen::Quaterniond& R0_nm, double sigma_rad) {
  Add(std::make_shared<TiltPriorFactor>(R0_nm, sigma_rad), {q_nm_}, {}, FactorKind::kTilt, false);
}

int PoseGraph::CountFactors(FactorKind kind) const {
  return static_cast<int>(std::count_if(factors_.begin(), factors_.end(),
                                        [&](const auto& r) { return r->kind == kind; }));
}

double PoseGraph::RobustWeight(double s) const {
  const double a2 = cfg_.robust_scale * cfg_.robust_scale;
  switch (cfg_.robust) {
    case RobustLoss::kHuber:
      return s <= a2 ? 1.0 : std::sqrt(a2 / s);
    case RobustLoss::kCauchy:
      return 1.0 / (1.0 + s / a2);
    default:
      return 1.0;
  }
}

void PoseGraph::Linearize(const Record& r, Eigen::VectorXd* res,
                          std::vector<Eigen::MatrixXd>* J) const {
  const Factor& f = *r.factor;
  const int m = f.num_residuals();
  const size_t nb = r.blocks.size();
  res->resize(m);
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> jr(nb);
  std::vector<double*> jp(nb);
  for (size_t k = 0; k < nb; ++k) {
    jr[k].resize(m, 3);
    jp[k] = jr[k].data();
  }
  std::vector<const double*> params(r.blocks.begin(), r.blocks.end());
  f.Evaluate(params.data(), res->data(), jp.data());
  double w = 1.0;
  if (r.robust) w = std::sqrt(RobustWeight(res->squaredNorm()));
  *res *= w;
  J->resize(nb);
  for (size_t k = 0; k < nb; ++k) (*J)[k] = w * jr[k];
}

double PoseGraph::Cost() const {
  double cost = 0;
  const double a = cfg_.robust_scale, a2 = a * a;
  for (const auto& r : factors_) {
    Eigen::VectorXd res(r->factor->num_residuals());
    std::vector<const double*> params(r->blocks.begin(), r->blocks.end());
    r->factor->Evaluate(params.data(), res.data(), nullptr);
    const double s = res.squaredNorm();
    double rho = s;
    if (r->robust && cfg_.robust == RobustLoss::kHuber && s > a2) rho = 2 * a * std::sqrt(s) - a2;
    if (r->robust && cfg_.robust == RobustLoss::kCauchy) rho = a2 * std::log1p(s / a2);
    cost += 0.5 * rho;
  }
  return cost;
}

SolveReport PoseGraph::Solve(int max_iterations) {
  SolveReport rep;
  if (factors_.empty()) {
    rep.message = "no factors";
    return rep;
  }
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  std::unique_ptr<ceres::LossFunction> loss;
  if (cfg_.robust == RobustLoss::kHuber)
    loss = std::make_unique<ceres::HuberLoss>(cfg_.robust_scale);
  if (cfg_.robust == RobustLoss::kCauchy) {
    loss = std::make_unique<ceres::CauchyLoss>(cfg_.robust_scale);
  }
  std::set<double*> rotations;
  for (const auto& r : factors_) {
    problem.AddResidualBlock(r->cost.get(), r->robust ? loss.get() : nullptr, r->blocks);
    const auto& types = r->factor->block_types();
    for (size_t k = 0; k < types.size(); ++k) {
      if (types[k] == BlockType::kRotation) rotations.insert(r->blocks[k]);
    }
  }
  LeftRotationManifold manifold;
  for (double* q : rotations) problem.SetManifold(q, &manifold);
  ceres::Solver::Options so;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // J^T J is block-tridiagonal in the poses plus the dense rows of the 9 global parameters:
  // sparse Cholesky keeps an iteration linear in the window length (dense normal equations
  // grow with its cube).
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  } else {
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  }
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-9;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  rep.ok = summary.IsSolutionUsable();
  rep.initial_cost = summary.initial_cost;
  rep.final_cost = summary.final_cost;
  rep.iterations = static_cast<int>(summary.iterations.size());
  rep.message = summary.message;
  for (auto& n : nodes_) Eigen::Map<Eigen::Quaterniond>(n->q).normalize();
  Eigen::Map<Eigen::Quaterniond> map_q_nm(q_nm_);
  map_q_nm.normalize();
  return rep;
}

bool PoseGraph::MarginalizeOldest(std::string* why) {
  if (nodes_.empty()) {
    *why = "no node";
    return false;
  }
  const GraphNode& old = *nodes_.front();
  const int64_t id = old.id;
  std::vector<Record*> linked;
  for (auto& r : factors_) {
    if (std::find(r->nodes.begin(), r->nodes.end(), id) != r->nodes.end())
      linked.push_back(r.get());
  }
  // Tangent layout: the marginalised node's blocks first (R, t, and its GNSS bias z when a
  // factor uses it), then every other block they touch.
  std::vector<const double*> order = {old.q, old.p};
  for (Record* r : linked) {
    if (std::find(r->blocks.begin(), r->blocks.end(), old.z) != r->blocks.end()) {
      order.push_back(old.z);
      break;
    }
  }
  const int m = 3 * static_cast<int>(order.size());
  std::vector<BlockType> kept_types;
  std::vector<double*> kept;
  std::set<int64_t> kept_nodes;
  for (Record* r : linked) {
    const auto& types = r->factor->block_types();
    for (size_t k = 0; k < r->blocks.size(); ++k) {
      double* b = r->blocks[k];
      if (std::find(order.begin(), order.end(), b) != order.end()) continue;
      order.push_back(b);
      kept.push_back(b);
      kept_types.push_back(types[k]);
    }
    for (int64_t n : r->nodes) {
      if (n != id) kept_nodes.insert(n);
    }
  }
  const int n = 3 * static_cast<int>(order.size());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  for (Record* r : linked) {
    Eigen::VectorXd res;
    std::vector<Eigen::MatrixXd> J;
    Linearize(*r, &res, &J);
    std::vector<int> off(r->blocks.size());
    for (size_t k = 0; k < r->blocks.size(); ++k) {
      off[k] =
          3 * static_cast<int>(std::find(order.begin(), order.end(), r->blocks[k]) - order.begin());
    }
    for (size_t a = 0; a < J.size(); ++a) {
      b.segment<3>(off[a]) += J[a].transpose() * res;
      for (size_t c = 0; c < J.size(); ++c) {
        H.block<3, 3>(off[a], off[c]) += J[a].transpose() * J[c];
      }
    }
  }
  // Remove the node's factors and the node itself.
  factors_.erase(std::remove_if(factors_.begin(), factors_.end(),
                                [&](const auto& r) {
                                  return std::find(linked.begin(), linked.end(), r.get()) !=
                                         linked.end();
                                }),
                 factors_.end());
  nodes_.pop_front();
  const int k = n - m;
  if (k == 0) return true;
  // Schur complement on the marginalised blocks (pseudo-inverse: their information may be
  // rank deficient, e.g. a node with only a motion prior).
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> em(H.topLeftCorner(m, m));
  const Eigen::VectorXd lm = em.eigenvalues();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(m);
  for (int i = 0; i < m; ++i) inv[i] = lm[i] > 1e-12 * std::max(1.0, lm.maxCoeff()) ? 1 / lm[i] : 0;
  const Eigen::MatrixXd Hmm_inv =
      em.eigenvectors() * inv.asDiagonal() * em.eigenvectors().transpose();
  const Eigen::MatrixXd Hkm = H.bottomLeftCorner(k, m);
  const Eigen::MatrixXd Hs = H.bottomRightCorner(k, k) - Hkm * Hmm_inv * Hkm.transpose();
  const Eigen::VectorXd bs = b.tail(k) - Hkm * Hmm_inv * b.head(m);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Hs + Hs.transpose()));
  const Eigen::VectorXd lam = es.eigenvalues();
  const double lmax = lam.maxCoeff();
  std::vector<int> keep;
  for (int i = 0; i < k; ++i) {
    if (lam[i] > 1e-10 * std::max(lmax, 1e-12)) keep.push_back(i);
  }
  if (keep.empty()) {
    *why = "marginal information vanished";
    return true;
  }
  Eigen::MatrixXd S(keep.size(), k);
  Eigen::VectorXd e(keep.size());
  for (size_t i = 0; i < keep.size(); ++i) {
    const Eigen::VectorXd v = es.eigenvectors().col(keep[i]);
    const double s = std::sqrt(lam[keep[i]]);
    S.row(i) = s * v.transpose();
    e[i] = v.dot(bs) / s;
  }
  std::vector<std::vector<double>> x0;
  for (size_t i = 0; i < kept.size(); ++i) {
    const int sz = kept_types[i] == BlockType::kRotation ? 4 : 3;
    x0.emplace_back(kept[i], kept[i] + sz);
  }
  Add(std::make_shared<MarginalPriorFactor>(kept_types, std::move(x0), std::move(S), std::move(e)),
      kept, std::vector<int64_t>(kept_nodes.begin(), kept_nodes.end()), FactorKind::kMarginal,
      false);
  return true;
}

struct PoseGraph::Marginals::Impl {
  std::unordered_map<const double*, int> index;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  int n = 0;
};

PoseGraph::Marginals PoseGraph::ComputeMarginals() const {
  Marginals m;
  m.impl_ = std::make_shared<Marginals::Impl>();
  auto& index = m.impl_->index;
  int n = 0;
  for (const auto& r : factors_) {
    for (double* b : r->blocks) {
      if (index.emplace(b, n).second) n += 3;
    }
  }
  m.impl_->n = n;
  if (n == 0) return m;
  std::vector<Eigen::Triplet<double>> trip;
  for (const auto& r : factors_) {
    Eigen::VectorXd res;
    std::vector<Eigen::MatrixXd> J;
    Linearize(*r, &res, &J);
    for (size_t a = 0; a < J.size(); ++a) {
      for (size_t c = 0; c < J.size(); ++c) {
        const Eigen::Matrix3d h = J[a].transpose() * J[c];
        const int ra = index.at(r->blocks[a]), rc = index.at(r->blocks[c]);
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) trip.emplace_back(ra + i, rc + j, h(i, j));
        }
      }
    }
  }
  Eigen::SparseMatrix<double> H(n, n);
  H.setFromTriplets(trip.begin(), trip.end());
  m.impl_->ldlt.compute(H);
  if (m.impl_->ldlt.info() != Eigen::Success) return m;
  const Eigen::VectorXd D = m.impl_->ldlt.vectorD();
  // Positive pivots with a condition below 1e14 (double precision keeps ~2 digits in the
  // weakest direction). The gauge anchor alone has 1e10 of information (anchor_sigma_rad 1e-5):
  // 1e-12 of it flagged GNSS-observed directions (pivots 6e-3..1e-2, a 60 s run just after
  // initialisation) as singular, and those epochs went out with zero covariances.
  m.ok_ = D.minCoeff() > 1e-14 * std::max(1.0, D.maxCoeff());
  return m;
}

bool PoseGraph::Marginals::Joint(const std::vector<const double*>& blocks,
                                 Eigen::MatrixXd* cov) const {
  if (!ok_) return false;
  const int m = 3 * static_cast<int>(blocks.size());
  Eigen::MatrixXd sel = Eigen::MatrixXd::Zero(impl_->n, m);
  for (size_t k = 0; k < blocks.size(); ++k) {
    auto it = impl_->index.find(blocks[k]);
    if (it == impl_->index.end()) return false;
    sel.block<3, 3>(it->second, 3 * k).setIdentity();
  }
  const Eigen::MatrixXd X = impl_->ldlt.solve(sel);
  *cov = sel.transpose() * X;
  *cov = 0.5 * (*cov + cov->transpose());
  return cov->allFinite() && cov->diagonal().minCoeff() > 0;
}

bool PoseGraph::Covariance(const std::vector<const double*>& blocks, Eigen::MatrixXd* cov) const {
  return ComputeMarginals().Joint(blocks, cov);
}

void PoseGraph::DropOldest() {
  if (nodes_.empty()) return;
  const int64_t id = nodes_.front()->id;
  factors_.erase(std::remove_if(factors_.begin(), factors_.end(),
                                [&](const auto& r) {
                                  return std::find(r->nodes.begin(), r->nodes.end(), id) !=
                                         r->nodes.end();
                                }),
                 factors_.end());
  nodes_.pop_front();
}

}  // namespace p3::fusion
