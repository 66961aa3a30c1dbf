// Lattice sums for pnd0, λ0 and Σ 1/r, and the thread-count setting.
#include "kernel.hpp"

#include <omp.h>

#include <cmath>

#include "parallel.hpp"

namespace greenmps {

template <int Dim>
LatticeConstants latticeConstants(double re, double l0) {
  LatticeConstants c;
  const int reach = static_cast<int>(std::ceil(re / l0)) + 1;
  double sum_w = 0.0;
  double sum_wr2 = 0.0;
  int idx[3] = {0, 0, 0};
  const int side = 2 * reach + 1;
  int total = 1;
  for (int d = 0; d < Dim; ++d) total *= side;
  for (int n = 0; n < total; ++n) {
    int rest = n;
    double r2 = 0.0;
    for (int d = 0; d < Dim; ++d) {
      idx[d] = rest % side - reach;
      rest /= side;
      r2 += static_cast<double>(idx[d] * idx[d]) * l0 * l0;
    }
    const double r = std::sqrt(r2);
    const double w = weight(r, re);
    if (w > 0.0) {
      sum_w += w;
      sum_wr2 += w * r2;
      c.inverse_sum += 1.0 / r;
      c.inverse_cube_sum += 1.0 / (r * r2);
      ++c.neighbours;
    }
  }
  c.pnd0 = sum_w;
  c.lambda0 = sum_w > 0.0 ? sum_wr2 / sum_w : 0.0;
  return c;
}

template LatticeConstants latticeConstants<2>(double, double);
template LatticeConstants latticeConstants<3>(double, double);

void setThreadCount(int threads) {
  if (threads > 0) omp_set_num_threads(threads);
}

int threadCount() {
  return omp_get_max_threads();
}

}  // namespace greenmps
