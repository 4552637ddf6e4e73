// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the perception frame loaders. The first byte picks the
// loader (0 colour, 1 depth, 2 intrinsics, 3 PCD, modulo 4); the rest is the
// file's bytes, handed over as a real file (a memfd under /proc/self/fd), so
// the loaders run exactly as on a file on disk. Every failure must be
// InvalidArgument; a loaded frame must have the type the loader promises.
#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/gkgraph/types.h"
#include "perception/io.h"
#include "perception/planes.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

/// One memfd, rewritten for every input; its /proc path is what the loaders open.
class MemFile {
 public:
  MemFile() : fd_(memfd_create("gkplan-fuzz-frame", 0)) {
    gkplan::fuzz::Require(fd_ >= 0, "memfd_create failed");
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  const std::string& Write(const std::uint8_t* data, std::size_t size) {
    gkplan::fuzz::Require(ftruncate(fd_, 0) == 0, "ftruncate failed");
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
      gkplan::fuzz::Require(n > 0, "pwrite failed");
      done += static_cast<std::size_t>(n);
    }
    return path_;
  }

 private:
  int fd_;
  std::string path_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gkplan;
  if (size == 0) return 0;
  static MemFile file;
  const std::string& path = file.Write(data + 1, size - 1);
  try {
    switch (data[0] % 4) {
      case 0: {
        const cv::Mat color = perception::LoadColor(path);
        fuzz::Require(!color.empty() && color.type() == CV_8UC3, "LoadColor: not an 8UC3 image");
        perception::Intrinsics K;
        K.width = color.cols;
        K.height = color.rows;
        perception::CheckFrame(color, cv::Mat(color.size(), CV_16UC1, cv::Scalar(0)), K);
        break;
      }
      case 1: {
        const cv::Mat depth = perception::LoadDepth(path);
        fuzz::Require(!depth.empty() && depth.type() == CV_16UC1, "LoadDepth: not a 16UC1 image");
        break;
      }
      case 2: {
        const perception::Intrinsics K = perception::LoadIntrinsics(path);
        fuzz::Require(K.fx > 0 && K.fy > 0 && K.depth_scale > 0 && K.width > 0 && K.height > 0,
                      "LoadIntrinsics: accepted a non-positive focal length, scale or size");
        break;
      }
      default: {
        for (const auto& p : perception::LoadPcdPoints(path)) {
          fuzz::Require(p.allFinite(), "LoadPcdPoints: returned a non-finite point");
        }
        break;
      }
    }
  } catch (const InvalidArgument&) {
  }
  return 0;
}
