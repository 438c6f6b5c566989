// Records DDS topics into a rosbag2-style bag directory of MCAP files.
//
//   <output>/<name>_0.mcap, <name>_1.mcap, ...   (name = the directory's last component;
//                                                  a new file at max_file_size_bytes or
//                                                  max_file_duration_s, as rosbag2 splits)
//   <output>/metadata.yaml                        (rosbag2_bagfile_information, version 5)
//
// Threads: a discovery thread polls the participant's endpoints every discovery_period_s
// and subscribes to each new topic that has a remote writer, a known type (palpate's IDL
// registry) and passes the topic filter; writers appearing later are picked up. The DDS
// callback only stamps the sample (log time = CLOCK_REALTIME at receipt, publish time =
// the writer's source timestamp) and appends its bytes to a batch under a mutex; the writer
// thread swaps the batch out and does the MCAP encoding, chunking, compression and I/O, so
// the vendor's delivery thread never waits on the disk.
//
// Failure modes: the constructor throws std::runtime_error if the output directory exists
// or cannot be made, McapError{io} if the first file cannot be created; an I/O error later
// stops recording and is rethrown by stop(). Topics of unknown types are skipped with a
// warning naming the type.
#pragma once

#include <palpate/bag/mcap_writer.hpp>
#include <palpate/dds/participant.hpp>

#include <memory>
#include <string>
#include <vector>

namespace palpate::bag {

struct RecorderOptions {
  std::string output_dir;
  /// "": rosbag2's layout, a new directory holding <dir>_0.mcap, <dir>_1.mcap, ...
  /// "NAME": NAME.mcap, NAME_1.mcap, ... and metadata.yaml in output_dir, which may exist
  /// (a run folder) but must not hold a metadata.yaml or NAME.mcap yet.
  std::string file_name;
  std::vector<std::string> topics;  ///< ROS names; empty: every topic
  McapWriterOptions mcap;
  uint64_t max_file_size_bytes = 0;  ///< 0: no split by size
  double max_file_duration_s = 0;    ///< 0: no split by duration
  double discovery_period_s = 0.1;
};

struct RecordedTopic {
  std::string topic, type;     ///< ROS topic and ROS type name
  uint64_t received = 0;       ///< samples the DDS callback queued
  uint64_t written = 0;        ///< messages in the files
  int writers = 0;             ///< writers whose QoS is in offered_qos_profiles
  int matched = 0;             ///< writers the recorder's reader is matched with now
};

struct RecorderReport {
  std::vector<RecordedTopic> topics;
  std::vector<std::string> files;   ///< paths of the .mcap files
  double writer_cpu_s = 0;          ///< CPU time of the writer thread
  uint64_t bytes = 0;               ///< total size of the .mcap files
};

class Recorder {
 public:
  Recorder(std::shared_ptr<dds::Participant> participant, RecorderOptions options);
  /// Stops if stop() was not called (errors are logged there, not thrown).
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Unsubscribes, writes what is queued, closes the last file and writes metadata.yaml.
  RecorderReport stop();
  /// Counters so far (thread-safe).
  std::vector<RecordedTopic> topics() const;
  /// True once the writer thread stopped on an error; stop() then throws it.
  bool failed() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace palpate::bag
