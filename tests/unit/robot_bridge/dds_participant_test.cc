// SPDX-License-Identifier: Apache-2.0
// Participants: configuration, errors naming what is wrong, clean shutdown.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>

#include "core/gkgraph/types.h"
#include "robot_bridge/dds/topics.h"
#include "tests/unit/robot_bridge/dds_test_support.h"

namespace gkplan::dds {
namespace {

using gkplan::testing::DdsTest;
using gkplan::testing::kPatience;
using gkplan::testing::Matched;
using gkplan::testing::TestDomainId;
using ::testing::HasSubstr;

/// This process's scratch directory.
std::filesystem::path TempDir() {
  return std::filesystem::temp_directory_path() / ("gkplan-dds-test-" + std::to_string(getpid()));
}

/// A file of `text` in TempDir().
std::string TempFile(const std::string& name, const std::string& text) {
  std::filesystem::create_directories(TempDir());
  const auto path = TempDir() / name;
  std::ofstream(path) << text;
  return path.string();
}

template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

class ParticipantTest : public DdsTest {
 protected:
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(TempDir(), ec);
  }
};

TEST_F(ParticipantTest, DomainIdAbove232IsRejected) {
  EXPECT_EQ(ErrorOf([] { Participant p({300, ""}); }), "domain_id: 300: expected 0..232");
  EXPECT_THROW(Participant({300, ""}), InvalidArgument);
}

TEST_F(ParticipantTest, UnreadableConfigFileIsNamed) {
  EXPECT_EQ(ErrorOf([] { Participant p({TestDomainId(), "/nonexistent/cyclonedds.xml"}); }),
            "config_file: /nonexistent/cyclonedds.xml: cannot read (No such file or directory)");
}

TEST_F(ParticipantTest, ConfigurationCycloneRejectsIsReportedWithTheCall) {
  const std::string bad = TempFile("bad.xml", "<CycloneDDS><Domain><NoSuchSetting>1</NoSuchSetting></Domain></CycloneDDS>");
  const std::string error = ErrorOf([&] { Participant p({TestDomainId(), bad}); });
  EXPECT_THAT(error, HasSubstr("dds_create_domain(domain " + std::to_string(TestDomainId())));
  EXPECT_THAT(error, HasSubstr(bad));
  EXPECT_THAT(error, HasSubstr("Error (-1)"));
}

TEST_F(ParticipantTest, OneDomainCannotHaveTwoConfigurationsInOneProcess) {
  const Participant from_env(Options());
  // The same file named explicitly is the same configuration.
  const Participant explicit_file({TestDomainId(), GKPLAN_DDS_LOOPBACK_CONFIG});
  EXPECT_EQ(explicit_file.config_file(), GKPLAN_DDS_LOOPBACK_CONFIG);
  std::ifstream in(GKPLAN_DDS_LOOPBACK_CONFIG);
  const std::string copy = TempFile("copy.xml", std::string(std::istreambuf_iterator<char>(in), {}));
  const std::string error = ErrorOf([&] { Participant p({TestDomainId(), copy}); });
  EXPECT_THAT(error, HasSubstr("already open in this process with file://" GKPLAN_DDS_LOOPBACK_CONFIG));
  EXPECT_THAT(error, HasSubstr("cannot also use file://" + copy));
}

TEST_F(ParticipantTest, ReaderOutlivesItsParticipantObjectAndTheDomainClosesWithTheLast) {
  std::optional<Reader<EeStateTopic>> reader;
  {
    const Participant participant(Options());
    reader.emplace(participant);
  }
  {
    const Participant other(Options());
    Writer<EeStateTopic> writer(other);
    ASSERT_TRUE(Matched(writer, *reader));
    EeState state;
    state.command_seq = 5;
    writer.Write(state);
    const auto got = reader->Take(kPatience);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->command_seq, 5u);
  }
  reader.reset();
  // Everything of the domain is gone, so it can open again with another
  // configuration.
  std::ifstream in(GKPLAN_DDS_LOOPBACK_CONFIG);
  const std::string copy = TempFile("reopen.xml", std::string(std::istreambuf_iterator<char>(in), {}));
  const Participant reopened({TestDomainId(), copy});
  Writer<EeStateTopic> writer(reopened);
  Reader<EeStateTopic> again(reopened);
  EXPECT_TRUE(Matched(writer, again));
}

TEST_F(ParticipantTest, DefaultDomainIdComesFromRosDomainId) {
  setenv("ROS_DOMAIN_ID", "42", 1);
  EXPECT_EQ(DefaultDomainId(), 42u);
  setenv("ROS_DOMAIN_ID", "4x", 1);
  EXPECT_EQ(DefaultDomainId(), 0u);
  setenv("ROS_DOMAIN_ID", "233", 1);
  EXPECT_EQ(DefaultDomainId(), 0u);
  unsetenv("ROS_DOMAIN_ID");
  EXPECT_EQ(DefaultDomainId(), 0u);
}

TEST_F(ParticipantTest, DdsErrorNamesTheCallAndTheReturnCode) {
  const DdsError error("dds_create_topic(rt/gkplan/candidates)", -3);
  EXPECT_STREQ(error.what(), "dds_create_topic(rt/gkplan/candidates): Bad Parameter (-3)");
  EXPECT_EQ(error.retcode(), -3);
}

TEST(ReserveDomainId, EachCallHoldsADifferentIdInTheRange) {
  const std::uint32_t a = ReserveDomainId(200);
  const std::uint32_t b = ReserveDomainId(200);
  EXPECT_NE(a, b);
  for (std::uint32_t id : {a, b}) {
    EXPECT_GE(id, 200u);
    EXPECT_LE(id, kMaxDomainId);
  }
}

TEST(ReserveDomainId, AnotherProcessNeverGetsAnIdThisOneHolds) {
  const std::uint32_t a = ReserveDomainId(200);
  const std::uint32_t b = ReserveDomainId(200);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child reserves as many ids as it can: none may be the parent's.
    int status = 0;
    for (int k = 0; k < 40; ++k) {
      try {
        const std::uint32_t id = ReserveDomainId(200);
        if (id == a || id == b) status = 1;
      } catch (const std::runtime_error&) {
        break;  // the range is exhausted
      }
    }
    ::_exit(status);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the child was given an id the parent holds";
}

TEST(ReserveDomainId, AFirstIdAboveTheMaximumIsRefused) {
  EXPECT_THROW(ReserveDomainId(kMaxDomainId + 1), std::runtime_error);
}

}  // namespace
}  // namespace gkplan::dds
