// SPDX-License-Identifier: Apache-2.0
// One of the two translation units that include PCL (see CMakeLists.txt).
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "core/gkgraph/types.h"
#include "perception/planes.h"

namespace gkplan::perception {

std::vector<Eigen::Vector3f> LoadPcdPoints(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InvalidArgument(path + ": cannot open file");
  // PCL's reader misbehaves on arbitrary bytes; a PCD header always names
  // its FIELDS before the DATA line, so check for that first.
  // PCL 1.13's reader also crashes (SIGSEGV) on a header line it does not
  // know, e.g. "FOO 1" between VERSION and FIELDS (found by
  // tests/fuzz/fuzz_perception_frame), so every line must be one of its own.
  static const std::set<std::string> kHeaderKeys = {"VERSION", "FIELDS", "SIZE",   "TYPE", "COUNT",
                                                    "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  std::string line;
  bool fields = false, data = false, known = false;
  for (int k = 0; k < 16 && std::getline(in, line); ++k) {
    std::istringstream words(line);
    std::string key;
    if (!(words >> key) || key[0] == '#') continue;
    if (kHeaderKeys.count(key) == 0 && !known) break;  // not a PCD header at all: the message below
    known = true;
    if (kHeaderKeys.count(key) == 0) {
      throw InvalidArgument(path + ": line " + std::to_string(k + 1) + ": unknown PCD header field \"" + key.substr(0, 32) +
                            "\" (expected VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA)");
    }
    fields = fields || key == "FIELDS";
    if (key == "DATA") {
      data = true;
      break;
    }
  }
  if (!fields || !data) throw InvalidArgument(path + ": not a readable PCD file with x, y, z fields");
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::PCDReader reader;
  // PCL prints its own complaint to stderr as well; the exception is what callers see.
  if (reader.read(path, cloud) < 0) throw InvalidArgument(path + ": not a readable PCD file with x, y, z fields");
  std::vector<Eigen::Vector3f> points;
  points.reserve(cloud.size());
  for (const auto& p : cloud) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) points.emplace_back(p.x, p.y, p.z);
  }
  return points;
}

}  // namespace gkplan::perception
