# SPDX-License-Identifier: Apache-2.0
# Sanitizer and fuzzing flags for every target of the build (docs/reliability.md).
#
# GKPLAN_SANITIZE: a list of -fsanitize= values, e.g. "address;undefined"
#   (preset asan) or "thread" (preset tsan). Every translation unit of ours is
#   instrumented; the Debian libraries (gRPC, protobuf, Cyclone DDS, PCL) are
#   not, which AddressSanitizer and UBSan tolerate and ThreadSanitizer mostly
#   does (tests/tsan.supp lists what it reports inside them).
# GKPLAN_FUZZ: build tests/fuzz with libFuzzer (clang only): every target gets
#   -fsanitize=fuzzer-no-link coverage, the fuzz executables -fsanitize=fuzzer.
set(GKPLAN_SANITIZE "" CACHE STRING "Sanitizers for every target: address;undefined, thread, or empty")
option(GKPLAN_FUZZ "Build the fuzz targets of tests/fuzz with libFuzzer (needs clang)" OFF)

if(GKPLAN_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GKPLAN_FUZZ needs clang (libFuzzer); use the fuzz preset (clang-14)")
endif()

if(GKPLAN_SANITIZE)
  list(JOIN GKPLAN_SANITIZE "," gkplan_sanitize_list)
  # -fno-sanitize-recover: a UBSan finding fails the test instead of scrolling past.
  # -g1 gives the reports file:line. With the source directory mapped in the
  # debug info, ccache (base_dir set by deploy/) leaves the build directory
  # out of its key, so every clone of the tree shares these objects.
  add_compile_options(-fsanitize=${gkplan_sanitize_list} -fno-omit-frame-pointer -fno-sanitize-recover=all -g1
                      -fdebug-prefix-map=${CMAKE_SOURCE_DIR}=.)
  add_link_options(-fsanitize=${gkplan_sanitize_list})
  if("thread" IN_LIST GKPLAN_SANITIZE AND ("address" IN_LIST GKPLAN_SANITIZE))
    message(FATAL_ERROR "GKPLAN_SANITIZE: thread cannot be combined with address")
  endif()
  if("thread" IN_LIST GKPLAN_SANITIZE)
    # Debian's protobuf and abseil were compiled without ThreadSanitizer, and
    # their headers change class layouts under __SANITIZE_THREAD__ (protobuf
    # 3.21's MapFieldBase gains two counters): code of ours compiled with it
    # reads their objects at the wrong offsets (a SEGV in Map::FindHelper on
    # a google.protobuf.Struct the library built). So our translation units
    # see the libraries' layout; libstdc++'s own TSan switch is kept, and
    # GKPLAN_TSAN marks the build for our happens-before annotations
    # (core/tsan_annotations.h).
    add_compile_options(-U__SANITIZE_THREAD__ -D_GLIBCXX_TSAN=1 -DGKPLAN_TSAN=1)
  endif()
endif()

if(GKPLAN_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()
