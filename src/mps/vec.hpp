// Small fixed-size vectors for positions and velocities (Eigen fixed-size, no heap).
#pragma once

#include <Eigen/Core>

namespace greenmps {

template <int Dim>
using Vec = Eigen::Matrix<double, Dim, 1>;

}  // namespace greenmps
