// SO(3) helpers against Eigen's AngleAxis and finite differences.
#include <gtest/gtest.h>

#include <numbers>

#include "legged/model/so3.hpp"

namespace {

using namespace legged::so3;

std::vector<Vec3> samples() {
  return {Vec3(0.3, -0.2, 0.5),
          Vec3(1e-7, 2e-7, -1e-7),
          Vec3(0, 0, 0),
          Vec3(-1.2, 0.4, 2.0),
          Vec3(0, 0, std::numbers::pi - 1e-6),
          Vec3(2.0, -1.0, 0.5).normalized() * 3.1};
}

TEST(So3, HatIsTheCrossProduct) {
  const Vec3 a(1, 2, 3), b(-0.5, 0.25, 4);
  EXPECT_TRUE((hat(a) * b).isApprox(a.cross(b)));
  EXPECT_TRUE(vee(hat(a)).isApprox(a));
}

TEST(So3, ExpMatchesAngleAxis) {
  for (const Vec3& xi : samples()) {
    const double theta = xi.norm();
    const Mat3 expected = theta > 0 ? Eigen::AngleAxisd(theta, xi / theta).toRotationMatrix() : Mat3::Identity();
    EXPECT_LT((exp(xi) - expected).norm(), 1e-12) << xi.transpose();
    EXPECT_LT((exp(xi) * exp(xi).transpose() - Mat3::Identity()).norm(), 1e-12);
  }
}

TEST(So3, LogInvertsExp) {
  for (const Vec3& xi : samples()) {
    EXPECT_LT((log(exp(xi)) - xi).norm(), 1e-6 * std::max(1.0, xi.norm())) << xi.transpose();
  }
  // Exactly pi: either sign of the axis is the same rotation.
  const Vec3 pi_x(std::numbers::pi, 0, 0);
  EXPECT_LT((exp(log(exp(pi_x))) - exp(pi_x)).norm(), 1e-9);
}

TEST(So3, RightJacobianByFiniteDifferences) {
  for (const Vec3& xi : samples()) {
    if (xi.norm() > 3.0) continue;  // near pi the log used below wraps
    const Mat3 jr = right_jacobian(xi);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d(k) = h;
      // exp(xi + d) = exp(xi) exp(Jr d)  =>  Jr d = log(exp(xi)^T exp(xi + d))
      const Vec3 col = log(exp(xi).transpose() * exp(xi + d)) / h;
      EXPECT_LT((col - jr.col(k)).norm(), 1e-5) << "xi " << xi.transpose() << " column " << k;
    }
    EXPECT_LT((right_jacobian_inverse(xi) * jr - Mat3::Identity()).norm(), 1e-9) << xi.transpose();
  }
}

}  // namespace
