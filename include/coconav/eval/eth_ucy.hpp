// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Loader of ETH/UCY scene files (`frame ped x y`, one observation per line, tab or space
/// separated, ids possibly written as floats). Offline evaluation helper: allocates freely,
/// never used by the per-cycle core. Depends on Eigen and the standard library only.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <istream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "coconav/core/types.hpp"

namespace coconav {
namespace eval {

/// One listed frame, mapped onto the integer planning-step grid.
struct EthUcyFrame {
  std::int64_t step = 0;  ///< round((frame_id - first_frame) / frame_step)
  double frame_id = 0.0;  ///< as written in the file (the first one when frames were merged)
  std::vector<PedestrianObservation> pedestrians;
};

/// A whole scene. Frames not listed in the file are empty steps (nobody in view): the file
/// lists only non-empty frames (data README, quirk 4), so `frames` has gaps in `step`.
struct EthUcyScene {
  double frame_step = 0.0;           ///< frame-number difference of one step
  double first_frame = 0.0;          ///< frame_id of step 0
  std::vector<EthUcyFrame> frames;   ///< listed frames, increasing step
  std::int64_t rows = 0;             ///< observations read
  std::int64_t off_grid_frames = 0;  ///< frames more than 1e-6 steps off the grid (rounded)
  std::int64_t merged_frames = 0;    ///< listed frames that rounded onto an earlier one's step

  /// Step of the last listed frame (-1 when empty); steps 0..last_step() span the scene.
  std::int64_t last_step() const noexcept { return frames.empty() ? -1 : frames.back().step; }
};

/// Parses a scene. `frame_step <= 0` selects the smallest positive difference between
/// consecutive distinct frame ids (10 for the benchmark files, 6 for eth_native.txt).
/// `radius_m` is given to every pedestrian (the files carry no radii).
/// @throws std::runtime_error naming the line on a malformed line, a non-integer pedestrian
/// id, non-finite values, frames out of order, or when no step can be determined.
inline EthUcyScene parse_eth_ucy(std::istream& in, double frame_step = 0.0,
                                 double radius_m = 0.25) {
  struct Row {
    double frame, x, y;
    TrackId id;
  };
  std::vector<Row> rows;
  std::string line;
  std::int64_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    double f = 0, p = 0, x = 0, y = 0;
    std::string extra;
    if (!(ls >> f >> p >> x >> y) || (ls >> extra)) {
      throw std::runtime_error("line " + std::to_string(line_no) +
                               ": expected 4 numbers `frame ped x y`");
    }
    if (!std::isfinite(f) || !std::isfinite(p) || !std::isfinite(x) || !std::isfinite(y))
      throw std::runtime_error("line " + std::to_string(line_no) + ": non-finite value");
    if (p != std::round(p))
      throw std::runtime_error("line " + std::to_string(line_no) + ": non-integer ped id");
    if (!rows.empty() && f < rows.back().frame)
      throw std::runtime_error("line " + std::to_string(line_no) + ": frames not sorted");
    rows.push_back(Row{f, x, y, static_cast<TrackId>(std::llround(p))});
  }
  EthUcyScene scene;
  scene.rows = static_cast<std::int64_t>(rows.size());
  if (rows.empty()) return scene;
  if (!(frame_step > 0.0)) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const double d = rows[i].frame - rows[i - 1].frame;
      if (d > 0.0 && d < best) best = d;
    }
    frame_step = std::isfinite(best) ? best : 1.0;  // one listed frame: any step works
  }
  scene.frame_step = frame_step;
  scene.first_frame = rows.front().frame;
  double current_frame = std::numeric_limits<double>::quiet_NaN();
  for (const Row& r : rows) {
    if (r.frame != current_frame) {
      current_frame = r.frame;
      const double s = (r.frame - scene.first_frame) / frame_step;
      const auto step = static_cast<std::int64_t>(std::llround(s));
      if (std::fabs(s - static_cast<double>(step)) > 1e-6) ++scene.off_grid_frames;
      if (!scene.frames.empty() && scene.frames.back().step == step) {
        ++scene.merged_frames;
      } else {
        EthUcyFrame fr;
        fr.step = step;
        fr.frame_id = r.frame;
        scene.frames.push_back(fr);
      }
    }
    PedestrianObservation o;
    o.id = r.id;
    o.position = Vec2(r.x, r.y);
    o.radius_m = radius_m;
    scene.frames.back().pedestrians.push_back(o);
  }
  return scene;
}

/// Reads and parses a scene file. @throws std::runtime_error (file name and line in the text).
inline EthUcyScene load_eth_ucy(const std::string& path, double frame_step = 0.0,
                                double radius_m = 0.25) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  try {
    return parse_eth_ucy(in, frame_step, radius_m);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

/// Directory of the ETH/UCY files: env COCONAV_ETH_UCY_DIR if set and non-empty, else
/// `fallback` (pass the COCONAV_ETH_UCY_DEFAULT_DIR compile definition).
inline std::string eth_ucy_dir(const char* fallback) {
  const char* env = std::getenv("COCONAV_ETH_UCY_DIR");
  if (env != nullptr && *env != '\0') return env;
  return fallback != nullptr ? fallback : "";
}

}  // namespace eval
}  // namespace coconav
