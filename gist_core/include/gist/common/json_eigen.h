// nlohmann-json conversions for fixed-size Eigen vectors, as JSON arrays.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace nlohmann {

template <typename Scalar, int N>
struct adl_serializer<Eigen::Matrix<Scalar, N, 1>> {
  static void to_json(json& j, const Eigen::Matrix<Scalar, N, 1>& v) {
    j = json::array();
    for (int i = 0; i < N; ++i) j.push_back(v[i]);
  }
  static void from_json(const json& j, Eigen::Matrix<Scalar, N, 1>& v) {
    if (!j.is_array() || j.size() != static_cast<size_t>(N)) {
      throw json::type_error::create(
          302, "expected an array of " + std::to_string(N) + " numbers", &j);
    }
    for (int i = 0; i < N; ++i)
      v[i] = j.at(static_cast<size_t>(i)).get<Scalar>();
  }
};

}  // namespace nlohmann
