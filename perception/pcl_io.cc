// SPDX-License-Identifier: Apache-2.0
// One of the two translation units that include PCL (see CMakeLists.txt).
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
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
  std::vector<std::string> names, types;     // FIELDS and TYPE (I, U or F)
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
  std::size_t field_count = 0, types = 0;
  bool width = false;
  int data_line = 0;  // 1-based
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
      header.names.clear();
      for (std::string name; words >> name;) header.names.push_back(name);
      field_count = header.names.size();
    } else if (key == "TYPE") {
      header.types.clear();
      for (std::string type; words >> type;) {
        if (type != "I" && type != "U" && type != "F") {
          throw InvalidArgument(where + ": TYPE \"" + type.substr(0, 32) + "\": expected I, U or F");
        }
        header.types.push_back(type);
      }
      types = header.types.size();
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
      data_line = k + 1;
      words >> header.data;
      if (header.data != "ascii" && header.data != "binary" && header.data != "binary_compressed") {
        throw InvalidArgument(where + ": DATA \"" + header.data.substr(0, 32) +
                              "\": expected ascii, binary or binary_compressed");
      }
      data = true;
      break;
    }
  }
  if (!fields || !data) throw InvalidArgument(path + ": not a readable PCD file with x, y, z fields");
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
  // x, y and z: one F value of 4 or 8 bytes each; where they are in a point.
  std::array<std::size_t, 3> value_index{}, byte_offset{}, bytes{};
  std::array<bool, 3> found{};
  std::size_t values = 0, step = 0;
  for (std::size_t f = 0; f < field_count; ++f) {
    const std::size_t count = header.counts.empty() ? 1 : static_cast<std::size_t>(header.counts[f]);
    const std::string& name = header.names[f];
    if (name.size() == 1 && name[0] >= 'x' && name[0] <= 'z') {
      const auto axis = static_cast<std::size_t>(name[0] - 'x');
      if (found[axis]) throw InvalidArgument(path + ": FIELDS names " + name + " twice");
      if (header.types[f] != "F" || count != 1 || (header.sizes[f] != 4 && header.sizes[f] != 8)) {
        throw InvalidArgument(path + ": field " + name + ": TYPE " + header.types[f] + ", SIZE " +
                              std::to_string(header.sizes[f]) + ", COUNT " + std::to_string(count) +
                              ", expected TYPE F, SIZE 4 or 8, COUNT 1");
      }
      found[axis] = true;
      value_index[axis] = values;
      byte_offset[axis] = step;
      bytes[axis] = static_cast<std::size_t>(header.sizes[f]);
    }
    values += count;
    step += count * static_cast<std::size_t>(header.sizes[f]);
  }
  if (!found[0] || !found[1] || !found[2]) throw InvalidArgument(path + ": not a readable PCD file with x, y, z fields");
  const std::uint64_t count = header.has_points ? header.points : header.width * header.height;
  std::vector<Eigen::Vector3f> points;
  const auto keep = [&points](double x, double y, double z) {
    // Organised clouds mark pixels without a return as NaN: skipped, as is a
    // coordinate beyond float's range (no sensor's return).
    const Eigen::Vector3f p(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    if (p.allFinite()) points.push_back(p);
  };
  if (count == 0) return points;
  if (header.data == "ascii") {
    // Read here rather than by PCL, whose ASCII reader ran out of memory on a
    // mutated body (libFuzzer, 2026-12-18): a point is a line of `values`
    // numbers; the line's number is in every error.
    points.reserve(static_cast<std::size_t>(count));
    std::uint64_t read = 0;
    for (int line_number = data_line + 1; read < count && std::getline(in, line); ++line_number) {
      std::istringstream words(line);
      std::vector<std::string> tokens;
      for (std::string word; words >> word && tokens.size() <= values;) tokens.push_back(word);
      if (tokens.empty()) continue;
      if (tokens.size() != values) {
        throw InvalidArgument(path + ": line " + std::to_string(line_number) + ": " +
                              (tokens.size() > values ? "more than " + std::to_string(values)
                                                      : std::to_string(tokens.size())) +
                              " values, expected " + std::to_string(values) + " (one point)");
      }
      std::array<double, 3> xyz{};
      for (std::size_t axis = 0; axis < 3; ++axis) {
        const std::string& token = tokens[value_index[axis]];
        char* end = nullptr;
        xyz[axis] = std::strtod(token.c_str(), &end);
        if (end == token.c_str() || *end != '\0') {
          throw InvalidArgument(path + ": line " + std::to_string(line_number) + ": " + std::string(1, static_cast<char>('x' + axis)) +
                                " \"" + token.substr(0, 32) + "\": expected a number");
        }
      }
      keep(xyz[0], xyz[1], xyz[2]);
      ++read;
    }
    if (read < count) {
      throw InvalidArgument(path + ": " + std::to_string(read) + " points after DATA, expected " + std::to_string(count) +
                            " (POINTS, or WIDTH x HEIGHT)");
    }
    return points;
  }
  if (header.data == "binary") {
    // Row-major points of `step` bytes right after the DATA line.
    const std::streamoff start = in.tellg();
    if (start < 0 || file_bytes < static_cast<std::uintmax_t>(start) + count * step) {
      throw InvalidArgument(path + ": " + std::to_string(file_bytes) + " bytes, too short for POINTS " +
                            std::to_string(count) + " of " + std::to_string(step) + " bytes after the header");
    }
    std::ifstream raw(path, std::ios::binary);
    raw.seekg(start);
    std::vector<char> point(step);
    points.reserve(static_cast<std::size_t>(count));
    for (std::uint64_t k = 0; k < count; ++k) {
      if (!raw.read(point.data(), static_cast<std::streamsize>(step))) {
        throw InvalidArgument(path + ": the data ends at point " + std::to_string(k) + " of " + std::to_string(count));
      }
      std::array<double, 3> xyz{};
      for (std::size_t axis = 0; axis < 3; ++axis) {
        if (bytes[axis] == 4) {
          float v = 0;
          std::memcpy(&v, point.data() + byte_offset[axis], sizeof v);
          xyz[axis] = v;
        } else {
          std::memcpy(&xyz[axis], point.data() + byte_offset[axis], sizeof(double));
        }
      }
      keep(xyz[0], xyz[1], xyz[2]);
    }
    return points;
  }
  // binary_compressed: PCL's reader (LZF), after the checks above bounded its buffers.
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::PCDReader reader;
  // PCL prints its own complaint to stderr as well; the exception is what callers see.
  if (reader.read(path, cloud) < 0) throw InvalidArgument(path + ": not a readable PCD file with x, y, z fields");
  points.reserve(cloud.size());
  for (const auto& p : cloud) keep(p.x, p.y, p.z);
  return points;
}

}  // namespace gkplan::perception
