// Side-by-side reference: Pinocchio's C++ on one of eda's URDFs, the iiwa14, the FR3 or the UR5
// (same state set, same work as crates/eda/benches/dynamics.rs). Built and run by bench/compare_pinocchio.sh; not part of the
// product. Prints one line per row and form: "<row>/<form> <median µs>", then a value check at
// one state.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>

#include <algorithm>
#include <fstream>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

using namespace pinocchio;

template <class F> double median_us(F f, int calls = 100000, int loops = 21) {
  std::vector<double> t;
  for (int l = 0; l < loops; ++l) {
    auto a = std::chrono::steady_clock::now();
    for (int i = 0; i < calls; ++i) f(i);
    auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::micro>(b - a).count() / calls);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

int main(int argc, char** argv) {
  // The model as Pinocchio's own URDF parser (Python bindings) read one of eda's URDFs, dumped
  // by compare_pinocchio.sh: a first line "n tip_parent tip R(9) p(3)" (the joints, and the tip
  // frame's joint and placement in it), then per joint "axis parent R(9) p(3) mass com(3) I(6:
  // xx xy yy xz yz zz) lo hi armature" (axis X, Y or Z: Pinocchio's revolute joint of that axis) (the armature read from the URDF's Drake transmissions, which
  // Pinocchio's parser skips, as eda's model applies it). argv[2] names the arm in the output.
  Model model;
  std::ifstream in(argv[1]);
  const std::string arm = argc > 2 ? argv[2] : "iiwa14";
  int n, tip_parent;
  double tr[9], tp[3];
  in >> n >> tip_parent;
  for (double& x : tr) in >> x;
  for (double& x : tp) in >> x;
  std::vector<double> armature(n);
  for (int i = 0; i < n; ++i) {
    char axis; int parent; double r[9], p[3], m, c[3], I[6], lo, hi;
    in >> axis >> parent;
    for (double& x : r) in >> x;
    for (double& x : p) in >> x;
    in >> m >> c[0] >> c[1] >> c[2];
    for (double& x : I) in >> x;
    in >> lo >> hi >> armature[i];
    Eigen::Matrix3d R; R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    const SE3 X(R, Eigen::Vector3d(p[0], p[1], p[2]));
    const std::string name = "j" + std::to_string(i + 1);
    JointIndex j = axis == 'X'   ? model.addJoint(parent, JointModelRX(), X, name)
                   : axis == 'Y' ? model.addJoint(parent, JointModelRY(), X, name)
                                 : model.addJoint(parent, JointModelRZ(), X, name);
    Eigen::Matrix3d Ic; Ic << I[0], I[1], I[3], I[1], I[2], I[4], I[3], I[4], I[5];
    model.appendBodyToJoint(j, Inertia(m, Eigen::Vector3d(c[0], c[1], c[2]), Ic), SE3::Identity());
    model.lowerPositionLimit[i] = lo;
    model.upperPositionLimit[i] = hi;
  }
  Eigen::Matrix3d TR; TR << tr[0], tr[1], tr[2], tr[3], tr[4], tr[5], tr[6], tr[7], tr[8];
  model.addFrame(Frame("tip", tip_parent, 0, SE3(TR, Eigen::Vector3d(tp[0], tp[1], tp[2])), OP_FRAME));
  for (int i = 0; i < n; ++i) model.armature[i] = armature[i];
  // the pen of eda's bench: 0.2 m beyond the tip along its z
  FrameIndex tip = model.getFrameId("tip");
  SE3 offset(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.2));
  FrameIndex pen = model.addFrame(Frame("pen", model.frames[tip].parentJoint, tip,
                                        model.frames[tip].placement * offset, OP_FRAME));
  Data data(model);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::VectorXd> q, v, a;
  for (int k = 0; k < 64; ++k) {
    Eigen::VectorXd qq(n), vv(n), aa(n);
    for (int i = 0; i < n; ++i) {
      double lo = model.lowerPositionLimit[i], hi = model.upperPositionLimit[i];
      qq[i] = 0.9 * (lo + (hi - lo) * u(rng));
      vv[i] = 2 * u(rng) - 1;
      aa[i] = 2 * u(rng) - 1;
    }
    q.push_back(qq); v.push_back(vv); a.push_back(aa);
  }
  Data::Matrix6x J(6, n);
  double sink = 0;
  // Each row in every correct form Pinocchio offers; compare_pinocchio.sh takes the fastest.
  // FK + tool pose + tool Jacobian: the forward pass and computeFrameJacobian (which runs the
  // forward pass again), or one computeJointJacobians (placements and joint Jacobians in one
  // pass), then the frame's placement and getFrameJacobian.
  printf("fk_tool_pose_jacobian/computeFrameJacobian %.4f\n", median_us([&](int i) {
    const auto& qq = q[i & 63];
    forwardKinematics(model, data, qq);
    updateFramePlacement(model, data, pen);
    J.setZero();
    computeFrameJacobian(model, data, qq, pen, LOCAL_WORLD_ALIGNED, J);
    sink += J(0, 0) + data.oMf[pen].translation()[0];
  }));
  printf("fk_tool_pose_jacobian/computeJointJacobians+getFrameJacobian %.4f\n", median_us([&](int i) {
    computeJointJacobians(model, data, q[i & 63]);
    updateFramePlacement(model, data, pen);
    J.setZero();
    getFrameJacobian(model, data, pen, LOCAL_WORLD_ALIGNED, J);
    sink += J(0, 0) + data.oMf[pen].translation()[0];
  }));
  printf("rnea/rnea %.4f\n", median_us([&](int i) { sink += rnea(model, data, q[i & 63], v[i & 63], a[i & 63])[0]; }));
  printf("crba/WORLD %.4f\n", median_us([&](int i) { sink += crba(model, data, q[i & 63], Convention::WORLD)(0, 0); }));
  printf("crba/LOCAL %.4f\n", median_us([&](int i) { sink += crba(model, data, q[i & 63], Convention::LOCAL)(0, 0); }));
  printf("aba/WORLD %.4f\n", median_us([&](int i) { sink += aba(model, data, q[i & 63], v[i & 63], a[i & 63], Convention::WORLD)[0]; }));
  printf("aba/LOCAL %.4f\n", median_us([&](int i) { sink += aba(model, data, q[i & 63], v[i & 63], a[i & 63], Convention::LOCAL)[0]; }));
  // The controller tick of eda's sim bench (control_step_iiwa14_joint_position_orientation) with
  // Pinocchio + Eigen (the iiwa only): at q0, q̇ fixed and t advancing, a minimum-jerk submovement for p0(t)
  // and ṗ0(t), FK + the pen's pose and Jacobian, then joint damping −B q̇, a position impedance
  // Jvᵀ [K (p0 − p) + B (ṗ0 − ṗ)] and an orientation impedance Jωᵀ [K R log(Rᵀ R0) − B ω].
  if (arm == "iiwa14") {
    Eigen::VectorXd q0(7), qd(7), tau(7);
    q0 << 0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0;
    qd << 0.1, -0.2, 0.1, 0.05, -0.1, 0.2, 0.3;
    forwardKinematics(model, data, q0);
    updateFramePlacement(model, data, pen);
    const Eigen::Vector3d start = data.oMf[pen].translation() - Eigen::Vector3d(0, 0, 0.02);
    const Eigen::Matrix3d R0 = data.oMf[pen].rotation();
    const Eigen::Vector3d amp(0.05, 0.02, 0.0);
    const double T = 1e6, Kp = 400, Bp = 40, Kr = 50, Br = 5, Bq = 1;
    long k = 0;
    printf("control_tick/pinocchio+eigen %.4f\n", median_us([&](int) {
      const double t = ++k * 1e-6, s = t / T;
      const double sh = s * s * s * (10 - 15 * s + 6 * s * s);
      const double sdh = s * s * (30 - 60 * s + 30 * s * s) / T;
      const Eigen::Vector3d p0 = start + amp * sh, pd0 = amp * sdh;
      computeJointJacobians(model, data, q0);
      updateFramePlacement(model, data, pen);
      J.setZero();
      getFrameJacobian(model, data, pen, LOCAL_WORLD_ALIGNED, J);
      const auto& X = data.oMf[pen];
      const Eigen::Matrix<double, 6, 1> twist = J * qd;
      const Eigen::Vector3d f = Kp * (p0 - X.translation()) + Bp * (pd0 - twist.head<3>());
      const Eigen::Vector3d m = Kr * (X.rotation() * log3(X.rotation().transpose() * R0)) - Br * twist.tail<3>();
      tau.noalias() = -Bq * qd;
      tau.noalias() += J.topRows<3>().transpose() * f;
      tau.noalias() += J.bottomRows<3>().transpose() * m;
      sink += tau[0];
    }));
  }
  // Value check at one state, for eda's `model --json` to be compared against: the iiwa's
  // state of eda's tests, or 30 % into every joint's range with the same q̇ and τ.
  Eigen::VectorXd qc(n), vc(n), tc(n);
  const double vs[7] = {0.3, -0.2, 0.5, 0.1, -0.4, 0.6, 0.2};
  for (int i = 0; i < n; ++i) {
    const double lo = model.lowerPositionLimit[i], hi = model.upperPositionLimit[i];
    qc[i] = lo + 0.3 * (hi - lo);
    vc[i] = vs[i];
    tc[i] = i + 1;
  }
  if (arm == "iiwa14") qc << 0.1, 0.5, -0.3, -1.2, 0.4, 0.8, -0.2;
  crba(model, data, qc, Convention::WORLD);
  data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
  printf("check_q");
  for (int i = 0; i < n; ++i) printf(" %.17g", qc[i]);
  printf("\ncheck_M");
  for (int r = 0; r < n; ++r) for (int c = 0; c < n; ++c) printf(" %.15g", data.M(r, c));
  printf("\ncheck_rnea");
  Eigen::VectorXd tau = rnea(model, data, qc, vc, tc);
  for (int i = 0; i < n; ++i) printf(" %.15g", tau[i]);
  printf("\ncheck_aba");
  Eigen::VectorXd dd = aba(model, data, qc, vc, tc, Convention::WORLD);
  for (int i = 0; i < n; ++i) printf(" %.15g", dd[i]);
  printf("\nsink %g\n", sink);
}
