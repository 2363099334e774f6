// Side-by-side reference timing: forward dynamics (articulated-body algorithm) of the
// soft_capture_2joint system (System B, 14 one-DOF joints in the spec's kinematic order)
// with Pinocchio, the C++ rigid-body library. Built and run by benches/cpp/run.sh; it
// prints qdd at a test state (to compare with `kanegen eval`) and the median time per call.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>

using namespace pinocchio;

int main() {
  Model model;
  auto add = [&](JointIndex parent, const auto &jm, const SE3 &placement, const Inertia &inertia,
                 const char *name) {
    JointIndex j = model.addJoint(parent, jm, placement, name);
    model.appendBodyToJoint(j, inertia, SE3::Identity());
    return j;
  };
  const Inertia none = Inertia::Zero();
  const SE3 id = SE3::Identity();
  // Base: translations x, y, z in N, then the X-Y-Z rotation sequence; its inertia sits
  // on the last rotation (origin at the base's centre of mass).
  JointIndex j = add(0, JointModelPX(), id, none, "x0");
  j = add(j, JointModelPY(), id, none, "y0");
  j = add(j, JointModelPZ(), id, none, "z0");
  j = add(j, JointModelRX(), id, none, "a0");
  j = add(j, JointModelRY(), id, none, "b0");
  const Inertia base(200.0, Eigen::Vector3d::Zero(), Eigen::Vector3d(53.3, 53.3, 66.7).asDiagonal());
  j = add(j, JointModelRZ(), id, base, "c0");
  const Inertia segment(8.0, Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d(5.0, 5.0, 2.5).asDiagonal());
  for (int k = 0; k < 2; ++k) {
    // Joint k: offset d_k, the Z-line translation in the parent frame, then X-Y-Z angles.
    SE3 offset(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, k == 0 ? 0.5 : 1.0));
    j = add(j, JointModelPZ(), offset, none, "sz");
    j = add(j, JointModelRX(), id, none, "ax");
    j = add(j, JointModelRY(), id, none, "ay");
    j = add(j, JointModelRZ(), id, segment, "az");
  }
  model.gravity.setZero();  // System B has no gravity
  Data data(model);
  // The test state in kanegen's coordinate order
  // [x0 y0 z0 a0 b0 c0 ax1 ay1 az1 sz1 ax2 ay2 az2 sz2], permuted to Pinocchio's.
  const double qk[14] = {0.1, -0.2, 0.3, 0.05, -0.1, 0.2, 0.15, -0.25, 0.1, 0.05, -0.3, 0.2, 0.1, -0.02};
  const double vk[14] = {0.2, 0.1, -0.3, 0.4, -0.2, 0.1, 0.5, -0.4, 0.3, 0.1, -0.2, 0.3, 0.6, -0.1};
  const int perm[14] = {0, 1, 2, 3, 4, 5, 9, 6, 7, 8, 13, 10, 11, 12};  // pinocchio index -> kanegen index
  Eigen::VectorXd q(14), v(14), tau = Eigen::VectorXd::Zero(14);
  for (int i = 0; i < 14; ++i) {
    q[i] = qk[perm[i]];
    v[i] = vk[perm[i]];
  }
  aba(model, data, q, v, tau);
  std::printf("qdd (kanegen order):");
  for (int i = 0; i < 14; ++i) {
    int p = 0;
    while (perm[p] != i) ++p;
    std::printf(" %.15e", data.ddq[p]);
  }
  std::printf("\n");
  // Timing: batches of calls, median of the batches.
  std::vector<double> per_call;
  const int batches = 201, calls = 20000;
  double sink = 0;
  for (int b = 0; b < batches; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (int c = 0; c < calls; ++c) {
      q[0] += 1e-12;  // keep the optimizer from hoisting the call
      aba(model, data, q, v, tau);
      sink += data.ddq[0];
    }
    auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / calls);
  }
  std::sort(per_call.begin(), per_call.end());
  std::printf("pinocchio aba: median %.1f ns per call (min %.1f, max %.1f; %d x %d calls) [%g]\n",
              per_call[batches / 2], per_call.front(), per_call.back(), batches, calls, sink * 0);
  return 0;
}
