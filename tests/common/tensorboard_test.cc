// TensorBoard event files: CRC-32C against RFC 3720's vectors and TFRecord's mask; scalars and an
// image written by EventWriter read back by ReadEvents with their tags, values and steps; a
// flipped byte in a record's data or length, a truncated file and a record that is no Event are
// each reported naming the file and the record.
#include <gtest/gtest.h>
#include <unistd.h>

#include <climits>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/tensorboard/crc32c.h"
#include "common/tensorboard/event_reader.h"
#include "common/tensorboard/event_writer.h"
#include "common/tensorboard/tfrecord.h"
#include "common/text_file.h"
#include "tests/support/scratch_dir.h"

namespace socnav::common::tensorboard {
namespace {

namespace fs = std::filesystem;
using test_support::FreshDir;

// The message of the std::runtime_error `f` throws, or "" when it throws none.
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::string Bytes(std::initializer_list<int> values) {
  std::string s;
  for (const int v : values) s.push_back(static_cast<char>(v));
  return s;
}

TEST(TensorBoardCrc, MatchesTheCastagnoliCheckValueAndRfc3720Vectors) {
  EXPECT_EQ(Crc32c("123456789"), 0xE3069283u);
  EXPECT_EQ(Crc32c(""), 0u);
  std::string zeros(32, '\0'), ones(32, '\xFF'), up, down;
  for (int i = 0; i < 32; ++i) {
    up.push_back(static_cast<char>(i));
    down.push_back(static_cast<char>(31 - i));
  }
  EXPECT_EQ(Crc32c(zeros), 0x8A9136AAu);
  EXPECT_EQ(Crc32c(ones), 0x62A8AB43u);
  EXPECT_EQ(Crc32c(up), 0x46DD794Eu);
  EXPECT_EQ(Crc32c(down), 0x113FDB5Cu);
}

TEST(TensorBoardCrc, MaskRotatesRightBy15AndAddsTheDelta) {
  EXPECT_EQ(MaskCrc(0u), 0xa282ead8u);
  EXPECT_EQ(MaskCrc(1u), 0xa284ead8u);           // 1 rotated right by 15 is 1 << 17
  EXPECT_EQ(MaskCrc(0x8000u), 0xa282ead9u);      // bit 15 lands on bit 0
  EXPECT_EQ(MaskCrc(0xFFFFFFFFu), 0xa282ead7u);  // wraps around 2^32
  EXPECT_EQ(MaskedCrc32c("123456789"), MaskCrc(0xE3069283u));
}

TEST(TensorBoardRecord, FramesLengthAndDataWithTheirMaskedCrcs) {
  const std::string record = FrameRecord("abc");
  ASSERT_EQ(record.size(), 8u + 4u + 3u + 4u);
  EXPECT_EQ(record.substr(0, 8), Bytes({3, 0, 0, 0, 0, 0, 0, 0}));
  const uint32_t length_crc = MaskedCrc32c(record.substr(0, 8));
  const uint32_t data_crc = MaskedCrc32c("abc");
  const auto little_endian = [](uint32_t v) {
    return Bytes({static_cast<int>(v & 0xFF), static_cast<int>((v >> 8) & 0xFF),
                  static_cast<int>((v >> 16) & 0xFF), static_cast<int>(v >> 24)});
  };
  EXPECT_EQ(record.substr(8, 4), little_endian(length_crc));
  EXPECT_EQ(record.substr(12, 3), "abc");
  EXPECT_EQ(record.substr(15, 4), little_endian(data_crc));
  EXPECT_EQ(ParseRecords(record + FrameRecord(""), "x"), (std::vector<std::string>{"abc", ""}));
}

class TensorBoardEvents : public ::testing::Test {
 protected:
  // Writes the version record, two scalars and an image; returns the file's path.
  std::string WriteSample() {
    EventWriter writer((dir_ / "tb" / "learner").string());
    writer.WriteScalar("eval/mean/success_rate", 62.5, 1200);
    writer.WriteScalar("train/critic_loss", -0.25, 1300);
    writer.WriteImage("eval/trajectories", png_, 48, 64, 1300);
    return writer.path();
  }

  const fs::path dir_ = FreshDir("common", "tensorboard");
  const std::string png_ = Bytes({0x89, 'P', 'N', 'G', 0, 1, 2, 0xFF});
};

TEST_F(TensorBoardEvents, ScalarsAndAnImageReadBackWithTheirTagsValuesAndSteps) {
  const std::string path = WriteSample();
  char host[HOST_NAME_MAX + 1] = {};
  ASSERT_EQ(gethostname(host, sizeof(host) - 1), 0);
  const std::string name = fs::path(path).filename().string();
  EXPECT_EQ(name.rfind("events.out.tfevents.", 0), 0u) << name;
  EXPECT_EQ(name.substr(name.size() - std::string(host).size() - 1), "." + std::string(host));
  EXPECT_EQ(EventFilesIn((dir_ / "tb" / "learner").string()), std::vector<std::string>{path});

  const std::vector<tensorflow::Event> events = ReadEvents(path);
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].file_version(), "brain.Event:2");
  EXPECT_GT(events[0].wall_time(), 1.6e9);  // seconds since 1970, not since start-up
  const std::vector<ScalarEvent> scalars = ScalarsOf(events);
  ASSERT_EQ(scalars.size(), 2u);
  EXPECT_EQ(scalars[0].tag, "eval/mean/success_rate");
  EXPECT_EQ(scalars[0].step, 1200);
  EXPECT_FLOAT_EQ(scalars[0].value, 62.5f);
  EXPECT_EQ(scalars[1].tag, "train/critic_loss");
  EXPECT_EQ(scalars[1].step, 1300);
  EXPECT_FLOAT_EQ(scalars[1].value, -0.25f);
  ASSERT_EQ(events[3].summary().value_size(), 1);
  const tensorflow::Summary::Value& image = events[3].summary().value(0);
  EXPECT_EQ(image.tag(), "eval/trajectories");
  EXPECT_EQ(events[3].step(), 1300);
  EXPECT_EQ(image.image().height(), 48);
  EXPECT_EQ(image.image().width(), 64);
  EXPECT_EQ(image.image().colorspace(), 3);
  EXPECT_EQ(image.image().encoded_image_string(), png_);
}

TEST_F(TensorBoardEvents, AFlippedDataByteIsABadDataCrcOfThatRecord) {
  const std::string path = WriteSample();
  std::string bytes = ReadTextFile(path);
  const std::size_t second = FrameRecord(ReadEvents(path)[0].SerializeAsString()).size();
  bytes[second + 12 + 2] ^= 0x01;  // a data byte of record 1
  WriteTextFile(path, bytes);
  const std::string error = ErrorOf([&] { ReadEvents(path); });
  EXPECT_NE(error.find(path + ": record 1 "), std::string::npos) << error;
  EXPECT_NE(error.find("bad data CRC"), std::string::npos) << error;
}

TEST_F(TensorBoardEvents, AFlippedLengthByteIsABadLengthCrcOfThatRecord) {
  const std::string path = WriteSample();
  std::string bytes = ReadTextFile(path);
  const std::size_t second = FrameRecord(ReadEvents(path)[0].SerializeAsString()).size();
  bytes[second] ^= 0x04;  // the low byte of record 1's length
  WriteTextFile(path, bytes);
  const std::string error = ErrorOf([&] { ReadEvents(path); });
  EXPECT_NE(error.find(path + ": record 1 "), std::string::npos) << error;
  EXPECT_NE(error.find("bad length CRC"), std::string::npos) << error;
}

TEST_F(TensorBoardEvents, ATruncatedFileNamesItsLastRecord) {
  const std::string path = WriteSample();
  const std::string bytes = ReadTextFile(path);
  WriteTextFile(path, bytes.substr(0, bytes.size() - 3));  // the image's data CRC cut short
  const std::string error = ErrorOf([&] { ReadEvents(path); });
  EXPECT_NE(error.find(path + ": record 3 "), std::string::npos) << error;
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
  WriteTextFile(path, bytes + bytes.substr(0, 5));  // a header cut short after record 3
  const std::string header_error = ErrorOf([&] { ReadEvents(path); });
  EXPECT_NE(header_error.find(path + ": record 4 "), std::string::npos) << header_error;
  EXPECT_NE(header_error.find("truncated"), std::string::npos) << header_error;
}

TEST_F(TensorBoardEvents, ARecordThatIsNoEventIsNamed) {
  const std::string path = (dir_ / "events.out.tfevents.1.bad").string();
  WriteTextFile(path, FrameRecord(Bytes({0xFF, 0xFF, 0xFF})));
  const std::string error = ErrorOf([&] { ReadEvents(path); });
  EXPECT_EQ(error, path + ": record 0: unparsable Event");
}

TEST_F(TensorBoardEvents, AFolderThatCannotBeCreatedIsNamed) {
  const fs::path file = dir_ / "plain_file";
  WriteTextFile(file.string(), "x");
  const std::string error = ErrorOf([&] { EventWriter writer((file / "tb").string()); });
  EXPECT_NE(error.find((file / "tb").string() + ": cannot create the event folder"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace socnav::common::tensorboard
