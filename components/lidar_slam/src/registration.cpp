// Point-to-line / point-to-plane registration (LOAM section VI residuals), Gauss-Newton on
// SE(3) with Huber weights and LeGO-LOAM's degeneracy handling (Zhang et al., ICRA 2016:
// no update along eigen-directions of J^T J whose eigenvalue is under a threshold).
#include "p3/lidar/registration.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "p3/lidar/covariance.h"

namespace p3::lidar {
namespace {

constexpr int kNeighbours = kFitNeighbours;

struct Match {
  int src = -1;
  bool is_plane = true;
  Eigen::Vector3d c, v, nearest;  // point on primitive, normal (plane) / direction (line)
  Eigen::Matrix3d scatter;        // sum of (q - c)(q - c)^T of the k returns
  Eigen::Matrix3d eig_vec;        // eigen decomposition of scatter (ascending)
  Eigen::Vector3d eig_val;
  uint32_t nb[kNeighbours];  // the k returns (target tree indices)
};

// PCA of the k nearest target returns. Plane: every neighbour within 0.2 m of the plane
// (LOAM). Line: largest eigenvalue > 3x the middle one (LOAM). The search also finds the next
// neighbour: while the query stays within half the gap between the k-th and the (k+1)-th
// distance (or the search bound), the k nearest cannot change, so neither can the answer;
// *reuse_m = that radius (0 when fewer than k were found: the answer depends on the position).
bool FitPrimitive(const KdTree3f& tree, const Eigen::Vector3f& q, bool plane, double max_d2,
                  Match* m, float* reuse_m) {
  uint32_t idx[kNeighbours + 1];
  float d2[kNeighbours + 1];
  const int n = tree.Knn(q, kNeighbours + 1, idx, d2);
  *reuse_m = 0;
  if (n < kNeighbours || d2[kNeighbours - 1] > max_d2) return false;
  const float next2 = n > kNeighbours ? std::min(d2[kNeighbours], static_cast<float>(max_d2))
                                      : static_cast<float>(max_d2);
  *reuse_m = 0.5f * (std::sqrt(next2) - std::sqrt(d2[kNeighbours - 1]));
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int k = 0; k < kNeighbours; ++k) c += tree.point(idx[k]).cast<double>();
  c /= kNeighbours;
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (int k = 0; k < kNeighbours; ++k) {
    const Eigen::Vector3d d = tree.point(idx[k]).cast<double>() - c;
    S += d * d.transpose();
  }
  m->scatter = S;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(S);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  m->eig_vec = es.eigenvectors();
  m->eig_val = ev;
  for (int k = 0; k < kNeighbours; ++k) m->nb[k] = idx[k];
  if (plane) {
    // Neighbours spread in two directions (not one scan line), else the normal is noise.
    if (!(ev(1) > 0.05 * ev(2))) return false;
    m->v = es.eigenvectors().col(0);
    for (int k = 0; k < kNeighbours; ++k)
      if (std::fabs(m->v.dot(tree.point(idx[k]).cast<double>() - c)) > 0.05) return false;
  } else {
    if (!(ev(2) > 3.0 * ev(1))) return false;
    m->v = es.eigenvectors().col(2);
  }
  m->c = c;
  m->is_plane = plane;
  m->nearest = tree.point(idx[0]).cast<double>();
  return true;
}

// Residual r and its Jacobian J w.r.t. (dt, dr) at the transformed source point p' = R p + t.
// Plane: r = n.(p' - c) in row 0, other rows zero. Line: r = (I - d d^T)(p' - c), rank 2.
void Residual(const Match& m, const Eigen::Vector3d& Rp, const Eigen::Vector3d& pw,
              Eigen::Vector3d* r, Eigen::Matrix<double, 3, 6>* J) {
  Eigen::Matrix<double, 3, 6> Jp;
  Jp.leftCols<3>().setIdentity();
  Jp.rightCols<3>() = -Skew(Rp);  // d(p')/d(dr) for R = Exp(dr) R_hat
  if (m.is_plane) {
    r->setZero();
    J->setZero();
    (*r)(0) = m.v.dot(pw - m.c);
    J->row(0) = m.v.transpose() * Jp;
    return;
  }
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - m.v * m.v.transpose();
  *r = P * (pw - m.c);
  *J = P * Jp;
}

// d(residual)/d(target return b_j) through the centroid (1/k) and the eigenvector (first-order
// perturbation of a symmetric eigenproblem: dv_a = sum_{m != a} v_m v_m^T dS v_a / (l_a - l_m),
// dS v_a = db_j (b_j - c).v_a + (b_j - c) v_a.db_j, the centroid terms cancel). e = p' - c.
Eigen::Matrix3d ResidualWrtTargetReturn(const Match& m, const Eigen::Vector3d& bj,
                                        const Eigen::Vector3d& e) {
  const int a = m.is_plane ? 0 : 2;
  const Eigen::Vector3d v = m.eig_vec.col(a), q = bj - m.c;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const double gap = m.eig_val(a) - m.eig_val(k);
    if (k != a && std::fabs(gap) > 1e-12)
      M += m.eig_vec.col(k) * m.eig_vec.col(k).transpose() / gap;
  }
  const Eigen::Matrix3d dv = M * (q.dot(v) * Eigen::Matrix3d::Identity() + q * v.transpose());
  Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
  if (m.is_plane) {  // r = n.(p' - c)
    D.row(0) = e.transpose() * dv - v.transpose() / kNeighbours;
    return D;
  }
  // r = (I - d d^T)(p' - c)
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - v * v.transpose();
  return -(v.dot(e) * Eigen::Matrix3d::Identity() + v * e.transpose()) * dv - P / kNeighbours;
}

// 1/k + x^T S^-1 x with x and S restricted to the primitive (plane: 2D, line: 1D).
double FitFactor(const Match& m, const Eigen::Vector3d& foot) {
  const Eigen::Vector3d x = foot - m.c;
  Eigen::Matrix3d B;  // orthonormal basis: primitive directions first
  if (m.is_plane) {
    B.col(2) = m.v;
    B.col(0) = m.v.unitOrthogonal();
    B.col(1) = m.v.cross(B.col(0));
    const Eigen::Matrix2d S2 = B.leftCols<2>().transpose() * m.scatter * B.leftCols<2>();
    const Eigen::Vector2d x2 = B.leftCols<2>().transpose() * x;
    const double det = S2.determinant();
    if (!(det > 1e-12)) return 1.0;
    return 1.0 / kNeighbours + x2.dot(S2.inverse() * x2);
  }
  const double s1 = m.v.dot(m.scatter * m.v), x1 = m.v.dot(x);
  return s1 > 1e-12 ? 1.0 / kNeighbours + x1 * x1 / s1 : 1.0;
}

// Predicted variance of the residual (plane: along the normal; line: the 2D distance, trace):
// the source return's polar noise, rotated, plus the fitted primitive's (FitFactor times one
// target return's noise).
double ResidualVariance(const Match& m, const Eigen::Matrix3d& R, const Eigen::Vector3d& src,
                        const Eigen::Vector3d& pw, const PolarNoise& noise) {
  const Eigen::Vector3d d = pw - m.c;
  const Eigen::Vector3d foot =
      m.is_plane ? Eigen::Vector3d(pw - m.v * m.v.dot(d)) : Eigen::Vector3d(m.c + m.v * m.v.dot(d));
  const Eigen::Matrix3d S =
      R * PolarToCartesianCov(src, noise) * R.transpose() +
      std::max(1.0, FitFactor(m, foot)) * PolarToCartesianCov(m.nearest, noise);
  if (m.is_plane) return m.v.dot(S * m.v);
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - m.v * m.v.transpose();
  return (P * S * P).trace();
}

constexpr int kNever = -2;

}  // namespace

// Nearest-neighbour searches of one source layout against one target, kept across the
// iterations of a registration and across registrations (FeatureRegistration).
struct SearchCache {
  struct Cached {
    Eigen::Vector3f query = Eigen::Vector3f::Zero();  // transformed point last searched
    float reuse2 = 0;  // squared distance from query within which the answer is kept
    int fit = kNever;  // index in fits, -1 none found, kNever not searched yet
  };
  std::vector<Match> fits;    // every primitive fitted
  std::vector<Cached> cache;  // per source point (edges first)
  double max_d2 = -1;         // search bound the entries were found with
  bool valid = false;         // false: forget every entry at the next Prepare
  // Keeps the entries only for the same source size and search bound; keeps the memory.
  void Prepare(size_t n_src, double d2) {
    if (valid && cache.size() == n_src && max_d2 == d2) return;
    cache.assign(n_src, Cached{});
    fits.clear();
    fits.reserve(n_src);
    max_d2 = d2;
    valid = true;
  }
};

namespace {

class Solver {
 public:
  Solver(const std::vector<Eigen::Vector3f>* se, const std::vector<Eigen::Vector3f>* ss,
         const KdTree3f* te, const KdTree3f* ts, const RegistrationOptions& o, SearchCache* c)
      : src_e_(se), src_s_(ss), tgt_e_(te), tgt_s_(ts), opt_(o), sc_(c) {}

  void set_surf_normals(const std::vector<Eigen::Vector3f>* n) { src_s_normals_ = n; }

  RegistrationResult Run(const Eigen::Isometry3d& guess) {
    RegistrationResult res;
    Eigen::Matrix3d R = guess.linear();
    Eigen::Vector3d t = guess.translation();
    bool settled = false;  // last step small: residuals are now meaningful for the gate
    for (int it = 0; it < opt_.max_iterations; ++it) {
      if (it % std::max(1, opt_.reassociate_every) == 0) Associate(R, t, settled);
      if (static_cast<int>(matches_.size()) < opt_.min_correspondences) break;
      res.iterations = it + 1;
      Vector6d dx;
      if (!Step(R, t, &dx, &res.min_eigen)) break;
      t += dx.head<3>();
      R = ExpSO3(dx.tail<3>()) * R;
      settled = dx.head<3>().norm() < 0.05 && dx.tail<3>().norm() < 0.005;
      if (dx.head<3>().norm() < opt_.converge_dt_m && dx.tail<3>().norm() < opt_.converge_dr_rad) {
        res.converged = true;
        break;
      }
    }
    Eigen::Quaterniond qn(R);
    qn.normalize();
    R = qn.toRotationMatrix();
    if (opt_.final_association || matches_.empty()) Associate(R, t, true);
    Finish(R, t, &res);
    return res;
  }

 private:
  // Index in fits of the primitive for source point k at pw: a new nearest-neighbour search
  // and fit, or the previous one while the point stays within the radius where that search's
  // answer cannot change (FitPrimitive), or, without neighbours, reuse_match_dist_m, since
  // (-1: no primitive).
  int Search(const KdTree3f& tree, int k, const Eigen::Vector3d& pw, bool plane, double max_d2) {
    SearchCache::Cached& c = sc_->cache[k];
    const Eigen::Vector3f q = pw.cast<float>();
    if (c.fit != kNever && (q - c.query).squaredNorm() < c.reuse2) return c.fit;
    c.query = q;
    Match m;
    float exact_m = 0;
    const bool found = FitPrimitive(tree, q, plane, max_d2, &m, &exact_m);
    const float reuse_m = std::max(exact_m, static_cast<float>(opt_.reuse_match_dist_m));
    c.reuse2 = reuse_m * reuse_m;
    if (!found) return c.fit = -1;
    m.src = k;
    sc_->fits.push_back(m);
    return c.fit = static_cast<int>(sc_->fits.size()) - 1;
  }

  void Associate(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, bool gate) {
    matches_.clear();
    const double max_d2 = opt_.max_corr_dist_m * opt_.max_corr_dist_m;
    const int ne = src_e_ ? static_cast<int>(src_e_->size()) : 0;
    const int ns = src_s_ ? static_cast<int>(src_s_->size()) : 0;
    sc_->Prepare(ne + ns, max_d2);
    matches_.reserve(ne + ns);
    auto add = [&](const std::vector<Eigen::Vector3f>* src, const KdTree3f* tree, bool plane,
                   int offset) {
      if (!src || !tree || tree->size() < kNeighbours) return;
      for (size_t i = 0; i < src->size(); ++i) {
        const Eigen::Vector3d pw = R * (*src)[i].cast<double>() + t;
        const int f = Search(*tree, offset + static_cast<int>(i), pw, plane, max_d2);
        if (f < 0) continue;
        const Match& m = sc_->fits[f];
        if (plane && src_s_normals_ && opt_.max_normal_angle_rad > 0 &&
            std::fabs(m.v.dot(R * (*src_s_normals_)[i].cast<double>())) <
                std::cos(opt_.max_normal_angle_rad))
          continue;
        if (gate) {
          const Eigen::Vector3d d = pw - m.c;
          const double r = plane ? std::fabs(m.v.dot(d)) : (d - m.v * m.v.dot(d)).norm();
          if (r > opt_.max_residual_m) continue;
          if (opt_.max_residual_sigma > 0 &&
              r * r > opt_.max_residual_sigma * opt_.max_residual_sigma *
                          ResidualVariance(m, R, (*src)[i].cast<double>(), pw, opt_.noise))
            continue;
        }
        matches_.push_back(f);
      }
    };
    add(src_e_, tgt_e_, false, 0);
    add(src_s_, tgt_s_, true, src_e_ ? static_cast<int>(src_e_->size()) : 0);
  }

  Eigen::Vector3d Src(int k) const {
    const int ne = src_e_ ? static_cast<int>(src_e_->size()) : 0;
    return (k < ne ? (*src_e_)[k] : (*src_s_)[k - ne]).cast<double>();
  }

  double Weight(const Eigen::Vector3d& r) const {
    const double e = r.norm();
    return e <= opt_.huber_delta_m ? 1.0 : opt_.huber_delta_m / e;
  }

  // Sum of w J^T J, w J^T r and r^2 over the matches. A plane's residual is one row: its
  // J = [n^T, (R p x n)^T] (n^T times d(p')/d(dt, dr), Residual) enters as a rank-1 update.
  void NormalEquations(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, Matrix6d* H, Vector6d* g,
                       double* sq) const {
    Matrix6d Hs = Matrix6d::Zero();
    Vector6d gs = Vector6d::Zero();
    double sqs = 0;
    for (int f : matches_) {
      const Match& m = sc_->fits[f];
      const Eigen::Vector3d Rp = R * Src(m.src), pw = Rp + t;
      if (m.is_plane) {
        const double r = m.v.dot(pw - m.c);
        Vector6d j;
        j << m.v, Rp.cross(m.v);
        const double w = Weight(Eigen::Vector3d(r, 0, 0));
        Hs.selfadjointView<Eigen::Upper>().rankUpdate(j, w);
        gs += (w * r) * j;
        sqs += r * r;
        continue;
      }
      Eigen::Vector3d r;
      Eigen::Matrix<double, 3, 6> J;
      Residual(m, Rp, pw, &r, &J);
      const double w = Weight(r);
      Hs.triangularView<Eigen::Upper>() += w * J.transpose() * J;
      gs += w * J.transpose() * r;
      sqs += r.squaredNorm();
    }
    *H = Hs.selfadjointView<Eigen::Upper>();
    *g = gs;
    *sq = sqs;
  }

  // Gauss-Newton step restricted to the well-constrained eigen-directions.
  bool Step(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, Vector6d* dx,
            double* min_eigen) const {
    Matrix6d H;
    Vector6d g;
    double sq;
    NormalEquations(R, t, &H, &g, &sq);
    Eigen::SelfAdjointEigenSolver<Matrix6d> es(H);
    *min_eigen = es.eigenvalues()(0);
    Vector6d y = es.eigenvectors().transpose() * (-g);
    for (int k = 0; k < 6; ++k)
      y(k) = es.eigenvalues()(k) > opt_.degenerate_eigen ? y(k) / es.eigenvalues()(k) : 0.0;
    *dx = es.eigenvectors() * y;
    return dx->allFinite();
  }

  void Finish(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, RegistrationResult* res) const {
    res->T_target_source.linear() = R;
    res->T_target_source.translation() = t;
    Vector6d g;
    double sq;
    NormalEquations(R, t, &res->JtWJ, &g, &sq);
    Eigen::SelfAdjointEigenSolver<Matrix6d> es(res->JtWJ);
    res->min_eigen = es.eigenvalues()(0);
    res->degenerate = res->min_eigen < opt_.degenerate_eigen;
    res->rms_m = matches_.empty() ? 0 : std::sqrt(sq / matches_.size());
    res->ok = static_cast<int>(matches_.size()) >= opt_.min_correspondences &&
              res->T_target_source.matrix().allFinite();
    res->num_correspondences = static_cast<int>(matches_.size());
    if (!opt_.keep_correspondences) return;
    res->corr.reserve(matches_.size());
    for (int f : matches_) {
      const Match& m = sc_->fits[f];
      Correspondence c;
      c.src = Src(m.src);
      const Eigen::Vector3d pw = R * c.src + t;
      c.is_plane = m.is_plane;
      if (m.is_plane) {
        c.n = m.v;
        c.foot = pw - m.v * m.v.dot(pw - m.c);
      } else {
        c.d = m.v;
        c.foot = m.c + m.v * m.v.dot(pw - m.c);
      }
      c.nearest = m.nearest;
      c.fit_factor = FitFactor(m, c.foot);
      const KdTree3f& tree = m.is_plane ? *tgt_s_ : *tgt_e_;
      for (int k = 0; k < kNeighbours; ++k) {
        TargetReturn& b = c.fit[k];
        b.index = m.nb[k];
        b.point = tree.point(m.nb[k]).cast<double>();
        b.dr_db = ResidualWrtTargetReturn(m, b.point, pw - m.c);
      }
      Eigen::Vector3d r;
      Eigen::Matrix<double, 3, 6> J;
      Residual(m, R * c.src, pw, &r, &J);
      c.weight = Weight(r);
      res->corr.push_back(c);
    }
  }

  const std::vector<Eigen::Vector3f>*src_e_, *src_s_;
  const KdTree3f *tgt_e_, *tgt_s_;
  const std::vector<Eigen::Vector3f>* src_s_normals_ = nullptr;
  RegistrationOptions opt_;
  SearchCache* sc_;
  std::vector<int> matches_;  // the current association (indices in sc_->fits)
};

}  // namespace

void RegistrationTarget::Build(const std::vector<Eigen::Vector3f>& edge_pts,
                               const std::vector<Eigen::Vector3f>& surf_pts) {
  edges.Build(edge_pts);
  surfs.Build(surf_pts);
}

RegistrationResult RegisterFeatures(const std::vector<Eigen::Vector3f>& src_edges,
                                    const std::vector<Eigen::Vector3f>& src_surfs,
                                    const RegistrationTarget& target,
                                    const Eigen::Isometry3d& guess,
                                    const RegistrationOptions& opt) {
  SearchCache cache;
  Solver s(&src_edges, &src_surfs, &target.edges, &target.surfs, opt, &cache);
  return s.Run(guess);
}

RegistrationResult RegisterPointToPlane(const std::vector<Eigen::Vector3f>& src,
                                        const KdTree3f& target, const Eigen::Isometry3d& guess,
                                        const RegistrationOptions& opt,
                                        const std::vector<Eigen::Vector3f>* src_normals) {
  SearchCache cache;
  Solver s(nullptr, &src, nullptr, &target, opt, &cache);
  s.set_surf_normals(src_normals);
  return s.Run(guess);
}

}  // namespace p3::lidar

namespace p3::lidar {

FeatureRegistration::FeatureRegistration() : cache_(std::make_unique<SearchCache>()) {}
FeatureRegistration::FeatureRegistration(const RegistrationTarget& target) : FeatureRegistration() {
  SetTarget(target);
}
FeatureRegistration::~FeatureRegistration() = default;

void FeatureRegistration::SetTarget(const RegistrationTarget& target) {
  target_ = &target;
  cache_->valid = false;
}

RegistrationResult FeatureRegistration::Run(const std::vector<Eigen::Vector3f>& src_edges,
                                            const std::vector<Eigen::Vector3f>& src_surfs,
                                            const Eigen::Isometry3d& guess,
                                            const RegistrationOptions& opt) {
  if (!target_) return {};
  Solver s(&src_edges, &src_surfs, &target_->edges, &target_->surfs, opt, cache_.get());
  return s.Run(guess);
}

}  // namespace p3::lidar
