// Writes a known 2D particle set as VTU (and optionally a .pvd listing it) plus the expected
// points and pressures as CSV, for the independent reader check tests/python/check_vtu.py.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "run/vtu.hpp"

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::fprintf(stderr, "usage: %s OUT.vtu EXPECTED.csv [OUT.pvd]\n", argv[0]);
    return 2;
  }
  namespace fs = std::filesystem;
  try {
    fs::path vtu = argv[1];
    if (vtu.extension() != ".vtu") vtu += ".vtu";
    const fs::path csv = argv[2];

    // A 5 x 10 block of fluid at spacing 0.01 m with hydrostatic pressure, on two wall rows.
    constexpr double kDx = 0.01, kRho = 1000.0, kG = 9.81;
    greenmps::Particles<2> ps;
    for (int row = 0; row < 12; ++row) {
      for (int col = 0; col < 5; ++col) {
        const double x = kDx * col, y = kDx * (row - 2);
        const bool fluid = row >= 2;
        if (!fluid && col > 3) continue;  // 5*10 fluid + 2*4 wall = 58 particles
        ps.add(greenmps::Vec<2>(x, y), fluid ? greenmps::Kind::fluid : greenmps::Kind::wall,
               fluid ? -1 : 0, greenmps::Vec<2>(0.1 * col, -0.2 * row));
        ps.pressure.back() = fluid ? kRho * kG * (kDx * 9 - y) + 1.0 / 3.0 : -7.25 * (col + 1);
        ps.pnd.back() = 6.0 + 0.01 * row;
      }
    }
    greenmps::writeVtu<2>(vtu, ps, 0.125);

    std::FILE* f = std::fopen(csv.c_str(), "w");
    if (!f) throw std::runtime_error(csv.string() + ": cannot open for writing");
    std::fprintf(f, "x,y,z,pressure\n");
    for (std::size_t i = 0; i < ps.size(); ++i)
      std::fprintf(f, "%.17g,%.17g,%.17g,%.17g\n", ps.position[i][0], ps.position[i][1], 0.0,
                   ps.pressure[i]);
    if (std::fclose(f) != 0) throw std::runtime_error(csv.string() + ": write failed");

    if (argc == 4) {
      const fs::path pvd = argv[3];
      const fs::path base = pvd.has_parent_path() ? pvd.parent_path() : fs::path(".");
      greenmps::PvdIndex index(pvd);
      index.add(0.125, fs::relative(fs::absolute(vtu), fs::absolute(base)).generic_string());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "write_sample_vtu: %s\n", e.what());
    return 1;
  }
  return 0;
}
