// SPDX-License-Identifier: Apache-2.0
// One of the two translation units that include PCL (see CMakeLists.txt).
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/gkgraph/types.h"
#include "perception/planes.h"

namespace gkplan::perception {
namespace {

/// The header values PCL sizes its buffers from, as read from the file.
struct PcdHeader {
  std::vector<std::uint64_t> sizes, counts;  // bytes per value, values per field
  std::uint64_t width = 0, height = 1, points = 0;
  bool has_points = false;
  std::string data;  // ascii, binary or binary_compressed
};

/// `words`' remaining words as whole numbers in [lo, hi]; throws naming the line and the value.
std::vector<std::uint64_t> ReadCounts(std::istringstream& words, const std::string& where, const std::string& key,
                                      std::uint64_t lo, std::uint64_t hi, const char* expected) {
  std::vector<std::uint64_t> values;
  std::string word;
  while (words >> word) {
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc() || end != word.data() + word.size() || v < lo || v > hi) {
      throw InvalidArgument(where + ": " + key + " \"" + word.substr(0, 32) + "\": expected " + expected);
    }
    values.push_back(v);
  }
  if (values.empty()) throw InvalidArgument(where + ": " + key + ": no value, expected " + expected);
  return values;
}

/// Rejects a header whose sizes would make PCL allocate more than the file can hold: PCL
/// 1.13 sizes its buffers from SIZE, COUNT, WIDTH, HEIGHT and POINTS before reading a
/// point, so "SIZE 4 18446744073709551615 ..." ended in std::bad_alloc (found by
/// tests/fuzz/fuzz_perception_frame at 20 000 executions).
/// `file_bytes`: the file's size, 0 when it cannot be known (then 256 MiB bounds every DATA).
void CheckPcdSizes(const PcdHeader& h, std::size_t fields, std::uintmax_t file_bytes, const std::string& path) {
  if (h.sizes.size() != fields) {
    throw InvalidArgument(path + ": SIZE has " + std::to_string(h.sizes.size()) + " values, expected one per FIELDS entry (" +
                          std::to_string(fields) + ")");
  }
  if (!h.counts.empty() && h.counts.size() != fields) {
    throw InvalidArgument(path + ": COUNT has " + std::to_string(h.counts.size()) + " values, expected one per FIELDS entry (" +
                          std::to_string(fields) + ")");
  }
  std::uint64_t step = 0, values = 0;  // bytes and values per point (each count is at most 2^16)
  for (std::size_t f = 0; f < fields; ++f) {
    const std::uint64_t count = h.counts.empty() ? 1 : h.counts[f];
    step += h.sizes[f] * count;
    values += count;
  }
  const std::uint64_t points = h.has_points ? h.points : h.width * h.height;
  // Per point, an ascii file needs at least one character and a separator per value; a
  // binary file its bytes; a compressed one is bounded by 256 MiB decompressed.
  const bool bounded = h.data == "binary_compressed" || file_bytes == 0;
  const std::uint64_t per_point = h.data == "ascii" ? 2 * values : step;
  const std::uint64_t limit = bounded ? (std::uint64_t{256} << 20) : file_bytes;
  if (points != 0 && per_point > limit / points) {
    throw InvalidArgument(path + ": POINTS " + std::to_string(points) + " of " + std::to_string(step) +
                          " bytes each (DATA " + h.data + "): more than " +
                          (bounded ? std::string("256 MiB in memory")
                                      : "the file's " + std::to_string(file_bytes) + " bytes can hold"));
  }
}

}  // namespace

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
  std::size_t field_count = 0, types = 0, xyz = 0;
  bool width = false;
  PcdHeader header;
  constexpr std::uint64_t kMaxDim = std::numeric_limits<std::uint32_t>::max();
  for (int k = 0; k < 16 && std::getline(in, line); ++k) {
    std::istringstream words(line);
    std::string key;
    if (!(words >> key) || key[0] == '#') continue;
    if (kHeaderKeys.count(key) == 0 && !known) break;  // not a PCD header at all: the message below
    known = true;
    const std::string where = path + ": line " + std::to_string(k + 1);
    if (kHeaderKeys.count(key) == 0) {
      throw InvalidArgument(where + ": unknown PCD header field \"" + key.substr(0, 32) +
                            "\" (expected VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA)");
    }
    if (key == "FIELDS") {
      fields = true;
      field_count = 0;
      xyz = 0;
      for (std::string name; words >> name; ++field_count) xyz += name == "x" || name == "y" || name == "z";
    } else if (key == "TYPE") {
      types = 0;
      for (std::string type; words >> type; ++types) {
        if (type != "I" && type != "U" && type != "F") {
          throw InvalidArgument(where + ": TYPE \"" + type.substr(0, 32) + "\": expected I, U or F");
        }
      }
    } else if (key == "SIZE") {
      header.sizes = ReadCounts(words, where, key, 1, 8, "1, 2, 4 or 8 bytes per value");
      for (const std::uint64_t v : header.sizes) {
        if (v != 1 && v != 2 && v != 4 && v != 8) {
          throw InvalidArgument(where + ": SIZE \"" + std::to_string(v) + "\": expected 1, 2, 4 or 8 bytes per value");
        }
      }
    } else if (key == "COUNT") {
      header.counts = ReadCounts(words, where, key, 1, std::uint64_t{1} << 16, "1 to 65536 values per field");
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      const std::uint64_t v = ReadCounts(words, where, key, 0, kMaxDim, "a whole number below 2^32").front();
      if (key == "WIDTH") header.width = v, width = true;
      if (key == "HEIGHT") header.height = v;
      if (key == "POINTS") header.points = v, header.has_points = true;
    } else if (key == "DATA") {
      words >> header.data;
      if (header.data != "ascii" && header.data != "binary" && header.data != "binary_compressed") {
        throw InvalidArgument(where + ": DATA \"" + header.data.substr(0, 32) +
                              "\": expected ascii, binary or binary_compressed");
      }
      data = true;
      break;
    }
  }
  if (!fields || !data || xyz != 3) throw InvalidArgument(path + ": not a readable PCD file with x, y, z fields");
  // PCL sizes and converts from these without checking them (a missing TYPE
  // ended in UB in pcl::fromPCLPointCloud2, found by the libFuzzer target).
  if (!width) throw InvalidArgument(path + ": no WIDTH line before DATA, expected the number of points per row");
  if (types != field_count) {
    throw InvalidArgument(path + ": TYPE has " + std::to_string(types) + " values, expected one per FIELDS entry (" +
                          std::to_string(field_count) + ")");
  }
  std::error_code size_error;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, size_error);
  CheckPcdSizes(header, field_count, size_error ? 0 : file_bytes, path);
  if ((header.has_points ? header.points : header.width * header.height) == 0) return {};  // an empty cloud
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
