// SPDX-License-Identifier: Apache-2.0
// A main() for the fuzz targets in builds without libFuzzer (the gcc ci,
// asan and tsan presets), after OSS-Fuzz's StandaloneFuzzTargetMain: it runs
// LLVMFuzzerTestOneInput on every file of the given directories (the seed
// corpus and the regression inputs of crashes found and fixed) and then on
// -runs=N deterministic mutations of them (bit flips, interesting bytes and
// numbers, chunk erase/duplicate/insert, splices of two inputs). Not coverage
// guided: the fuzz preset's libFuzzer build is the real fuzzer; this keeps
// every target's code exercised by the ordinary test suite.
//
//   fuzz_plan_request [-runs=N] [-seed=S] [-max_len=BYTES] DIR|FILE...
//
// Before each mutated input it is written to ./crash-fuzz-input (or
// $GKPLAN_FUZZ_CRASH_FILE), so that a crash leaves the input behind; the file
// is removed when every input passed.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "tests/fuzz/mutator.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using gkplan::fuzz::Bytes;
using gkplan::fuzz::Mutator;

Bytes ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteBytes(const std::string& path, const Bytes& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t runs = 0;
  std::uint64_t seed = 1;
  std::size_t max_len = 1u << 20;
  std::vector<std::filesystem::path> inputs;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg.rfind("-runs=", 0) == 0) {
      runs = std::strtoull(arg.c_str() + 6, nullptr, 10);
    } else if (arg.rfind("-seed=", 0) == 0) {
      seed = std::strtoull(arg.c_str() + 6, nullptr, 10);
    } else if (arg.rfind("-max_len=", 0) == 0) {
      max_len = std::strtoull(arg.c_str() + 9, nullptr, 10);
    } else if (arg.rfind("-", 0) == 0) {
      std::fprintf(stderr, "%s: ignoring libFuzzer flag %s\n", argv[0], arg.c_str());
    } else if (std::filesystem::is_directory(arg)) {
      for (const auto& entry : std::filesystem::recursive_directory_iterator(arg)) {
        if (entry.is_regular_file()) inputs.push_back(entry.path());
      }
    } else if (std::filesystem::exists(arg)) {
      inputs.push_back(arg);
    } else {
      std::fprintf(stderr, "%s: %s: no such file or directory\n", argv[0], arg.c_str());
      return 2;
    }
  }
  std::sort(inputs.begin(), inputs.end());
  std::vector<Bytes> corpus;
  for (const auto& path : inputs) {
    corpus.push_back(ReadBytes(path));
    LLVMFuzzerTestOneInput(corpus.back().data(), corpus.back().size());
  }
  std::printf("%s: %zu corpus inputs passed\n", argv[0], corpus.size());
  if (runs > 0 && corpus.empty()) {
    std::fprintf(stderr, "%s: -runs needs at least one corpus input to mutate\n", argv[0]);
    return 2;
  }
  const char* crash_env = std::getenv("GKPLAN_FUZZ_CRASH_FILE");
  const std::string crash_file = crash_env != nullptr ? crash_env : "crash-fuzz-input";
  Mutator mutator(seed, max_len);
  std::mt19937_64 pick(seed ^ 0x9e3779b97f4a7c15ull);
  for (std::uint64_t r = 0; r < runs; ++r) {
    const Bytes& base = corpus[std::uniform_int_distribution<std::size_t>(0, corpus.size() - 1)(pick)];
    const Bytes& other = corpus[std::uniform_int_distribution<std::size_t>(0, corpus.size() - 1)(pick)];
    const Bytes input = mutator.Mutate(base, other);
    WriteBytes(crash_file, input);
    LLVMFuzzerTestOneInput(input.data(), input.size());
    if ((r + 1) % 5000 == 0) std::printf("%s: %llu mutated inputs passed\n", argv[0], static_cast<unsigned long long>(r + 1));
  }
  std::remove(crash_file.c_str());
  std::printf("%s: %llu mutated inputs passed (seed %llu)\n", argv[0], static_cast<unsigned long long>(runs),
              static_cast<unsigned long long>(seed));
  return 0;
}
