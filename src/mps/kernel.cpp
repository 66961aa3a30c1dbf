// Lattice sums for pnd0, λ0 and Σ 1/r, and the thread-count setting.
#include "mps/kernel.hpp"

#include <omp.h>

#include <cmath>

#include "mps/parallel.hpp"

namespace greenmps {

namespace {

/// The sums of LatticeConstants over lattice points, added one squared distance at a time.
class LatticeSums {
 public:
  explicit LatticeSums(double re) : re_(re) {}
  void add(double r2) {
    const double r = std::sqrt(r2);
    const double w = weight(r, re_);
    if (w > 0.0) {
      sum_w_ += w;
      sum_wr2_ += w * r2;
      c_.inverse_sum += 1.0 / r;
      c_.inverse_cube_sum += 1.0 / (r * r2);
      ++c_.neighbours;
    }
  }
  LatticeConstants result() const {
    LatticeConstants c = c_;
    c.pnd0 = sum_w_;
    c.lambda0 = sum_w_ > 0.0 ? sum_wr2_ / sum_w_ : 0.0;
    return c;
  }

 private:
  double re_;
  double sum_w_ = 0.0;
  double sum_wr2_ = 0.0;
  LatticeConstants c_;
};

}  // namespace

template <int Dim>
LatticeConstants latticeConstants(double re, double l0) {
  LatticeSums sums(re);
  const int reach = static_cast<int>(std::ceil(re / l0)) + 1;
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
    sums.add(r2);
  }
  return sums.result();
}

LatticeConstants rowLatticeConstants(double re, const RowLattice& lattice) {
  LatticeSums sums(re);
  const int rows = static_cast<int>(std::ceil(re / lattice.h)) + 1;
  const int columns = static_cast<int>(std::ceil(re / lattice.a)) + 2;  // + 1 for the shift
  for (int j = -rows; j <= rows; ++j) {
    const double offset = (j % 2 != 0) ? lattice.shift : 0.0;
    const double y = j * lattice.h;
    for (int i = -columns; i <= columns; ++i) {
      const double x = (i + offset) * lattice.a;
      sums.add(x * x + y * y);
    }
  }
  return sums.result();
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
