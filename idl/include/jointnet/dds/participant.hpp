#pragma once
/// Thin Fast DDS helpers: a participant created only from the project's XML profile file, typed
/// writers and readers whose QoS come from named XML profiles, and the domain/profile lookup.
///
/// Threading: a Reader's DDS listener only copies samples into value types (a bounded queue) and
/// wakes a Notifier; the node's own thread takes them and does the work (STYLE.md: no control
/// logic in listeners).
///
/// Lifetime: Writers and Readers keep a reference to their Participant and must be destroyed
/// before it (declare the Participant first).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "jointnet/dds/topics.hpp"

namespace jointnet::dds {

/// CLOCK_MONOTONIC in ns (the clock of every jointnet timestamp).
std::int64_t monotonic_ns() noexcept;

/// The QoS profile file to load. Order: `explicit_path` if not empty, else $JOINTNET_QOS_FILE if
/// set and not empty, else the source tree's deploy/qos/jointnet_qos.xml, else the installed
/// <prefix>/share/jointnet/qos/jointnet_qos.xml.
/// Throws std::runtime_error naming the path (and where it came from) if it does not exist.
std::filesystem::path find_qos_file(const std::string& explicit_path = {});

/// The DDS domain id: `cli_domain` if given, else $JOINTNET_DOMAIN if set, else 0.
/// Throws std::invalid_argument if the value is not an integer in [0, 232] (Fast DDS's port
/// mapping limit), naming where it came from.
int resolve_domain(std::optional<int> cli_domain);

/// Name of the default participant profile in deploy/qos/jointnet_qos.xml (localhost only).
inline constexpr const char* kDefaultParticipantProfile = "jointnet_default";

/// What a Participant is made of.
struct ParticipantOptions {
  std::string name = "jointnet";  ///< participant name as seen in discovery (e.g. "jointnet-agent-1")
  int domain = 0;                 ///< DDS domain id (see resolve_domain)
  std::string qos_file;           ///< profile file; empty: find_qos_file()
  std::string profile = kDefaultParticipantProfile;  ///< participant profile name in the file
};

/// Wakes a node's loop thread. notify() is called from DDS listener threads; the loop waits for a
/// generation change with a deadline (so it can also do periodic work).
class Notifier {
 public:
  void notify() noexcept;
  /// The current generation (increments on every notify()).
  std::uint64_t generation() const noexcept;
  /// Blocks until generation() != seen or `deadline` passes; returns generation().
  std::uint64_t wait_until(std::uint64_t seen, std::chrono::steady_clock::time_point deadline);

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
};

/// A DDS filter on a reader's topic (a ContentFilteredTopic in the DDS-SQL syntax).
struct ContentFilter {
  std::string expression;               ///< e.g. "joint_id = %0"
  std::vector<std::string> parameters;  ///< e.g. {"1"}
};
/// The filter a per-joint reader uses: joint_id = `joint_id`.
ContentFilter joint_filter(std::uint16_t joint_id);

/// One DomainParticipant created from an XML profile, with one Publisher and one Subscriber.
/// The QoS file is loaded with DomainParticipantFactory::load_XML_profiles_file; the participant's
/// QoS is the named profile's (get_participant_qos_from_profile), with only its name set from
/// `options.name`. Never built from a hand-made DomainParticipantQos.
class Participant {
 public:
  /// Throws std::runtime_error naming the file / profile / domain when the file does not load,
  /// the profile does not exist, or the participant cannot be created.
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant& native() noexcept { return *participant_; }
  int domain() const noexcept { return domain_; }
  const std::filesystem::path& qos_file() const noexcept { return qos_file_; }
  const std::string& profile() const noexcept { return profile_; }

  /// The topic of `Traits` (created and its type registered on first use). Used by Writer/Reader.
  template <class Traits>
  eprosima::fastdds::dds::Topic* topic() {
    return topic_impl(Traits::kName, [] { return static_cast<eprosima::fastdds::dds::TopicDataType*>(
                                          new typename Traits::PubSub()); });
  }
  /// A ContentFilteredTopic on `related` (created once per name).
  eprosima::fastdds::dds::ContentFilteredTopic* filtered_topic(
      eprosima::fastdds::dds::Topic* related, const ContentFilter& filter);
  eprosima::fastdds::dds::Publisher* publisher() noexcept { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() noexcept { return subscriber_; }

 private:
  eprosima::fastdds::dds::Topic* topic_impl(const char* name,
                                            eprosima::fastdds::dds::TopicDataType* (*make)());
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::map<std::string, eprosima::fastdds::dds::ContentFilteredTopic*> filtered_;
  std::mutex mutex_;
  int domain_ = 0;
  std::filesystem::path qos_file_;
  std::string profile_;
};

namespace detail {
/// Waits on a matched count with a deadline.
class MatchCounter {
 public:
  void set(int count) {
    {
      std::lock_guard lock(mutex_);
      count_ = count;
    }
    cv_.notify_all();
  }
  int get() const {
    std::lock_guard lock(mutex_);
    return count_;
  }
  bool wait_for_at_least(int n, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return count_ >= n; });
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  int count_ = 0;
};
[[noreturn]] void throw_entity_error(const char* what, const char* topic, const std::string& profile,
                                     const Participant& participant);
}  // namespace detail

/// A typed DataWriter of topic `Traits` (jointnet/dds/topics.hpp), QoS from an XML profile.
template <class Traits>
class Writer {
 public:
  using Value = typename Traits::Value;
  /// Throws std::runtime_error (naming topic, profile and file) if the writer cannot be created.
  explicit Writer(Participant& participant, const std::string& profile = Traits::kWriterProfile)
      : participant_(participant) {
    writer_ = participant.publisher()->create_datawriter_with_profile(
        participant.topic<Traits>(), profile, &listener_,
        eprosima::fastdds::dds::StatusMask::publication_matched());
    if (writer_ == nullptr)
      detail::throw_entity_error("data writer", Traits::kName, profile, participant);
  }
  ~Writer() { participant_.publisher()->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Converts and writes one sample. Returns false if DDS refused it.
  bool write(const Value& value) {
    to_msg(value, msg_);
    return writer_->write(&msg_);
  }
  /// Number of matched readers.
  int matched() const { return listener_.matched.get(); }
  /// Waits until at least `n` readers are matched; false on timeout.
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) {
    return listener_.matched.wait_for_at_least(n, timeout);
  }
  eprosima::fastdds::dds::DataWriter& native() noexcept { return *writer_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataWriterListener {
    void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                                const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
      matched.set(s.current_count);
    }
    detail::MatchCounter matched;
  };
  Participant& participant_;
  Listener listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  typename Traits::Msg msg_;
};

/// A sample as the node's thread receives it: the value and when the listener took it.
template <class Value>
struct Received {
  Value value;
  std::int64_t receive_ns = 0;  ///< CLOCK_MONOTONIC ns when the DDS listener took the sample
};

/// A typed DataReader of topic `Traits`, QoS from an XML profile, optionally on a
/// ContentFilteredTopic. Its listener copies each valid sample into a bounded queue of `capacity`
/// (preallocated; when full the oldest is dropped and counted) and notifies `notifier`.
template <class Traits>
class Reader {
 public:
  using Value = typename Traits::Value;
  /// Throws std::runtime_error (naming topic, profile and file) if the reader cannot be created.
  Reader(Participant& participant, Notifier* notifier = nullptr,
         std::optional<ContentFilter> filter = std::nullopt,
         const std::string& profile = Traits::kReaderProfile, std::size_t capacity = 64)
      : participant_(participant), listener_(*this), notifier_(notifier), queue_(capacity == 0 ? 1 : capacity) {
    eprosima::fastdds::dds::TopicDescription* description = participant.topic<Traits>();
    if (filter) {
      filter_ = *filter;
      description = participant.filtered_topic(participant.topic<Traits>(), *filter);
    }
    reader_ = participant.subscriber()->create_datareader_with_profile(
        description, profile, &listener_,
        eprosima::fastdds::dds::StatusMask::data_available() <<
            eprosima::fastdds::dds::StatusMask::subscription_matched());
    if (reader_ == nullptr)
      detail::throw_entity_error("data reader", Traits::kName, profile, participant);
  }
  ~Reader() { participant_.subscriber()->delete_datareader(reader_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes the oldest queued sample into `out`; false if none. Thread-safe.
  bool take(Received<Value>& out) {
    std::lock_guard lock(mutex_);
    if (size_ == 0) return false;
    out = std::move(queue_[head_]);
    head_ = (head_ + 1) % queue_.size();
    --size_;
    return true;
  }
  /// Waits until a sample is queued (or `timeout`), then takes it. For tools and tests.
  bool take_wait(Received<Value>& out, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const std::uint64_t seen = own_.generation();
      if (take(out)) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      own_.wait_until(seen, deadline);
    }
  }
  /// Samples dropped because the queue was full.
  std::uint64_t overflows() const noexcept { return overflows_.load(); }
  /// Number of matched writers.
  int matched() const { return listener_.matched.get(); }
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) {
    return listener_.matched.wait_for_at_least(n, timeout);
  }
  /// The filter this reader subscribes with (none: every instance of the topic).
  const std::optional<ContentFilter>& filter() const noexcept { return filter_; }
  eprosima::fastdds::dds::DataReader& native() noexcept { return *reader_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    explicit Listener(Reader& r) : owner(r) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        owner.push(from_msg(msg), monotonic_ns());
      }
    }
    void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                                 const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
      matched.set(s.current_count);
    }
    Reader& owner;
    typename Traits::Msg msg;
    detail::MatchCounter matched;
  };

  void push(Value&& value, std::int64_t receive_ns) {
    {
      std::lock_guard lock(mutex_);
      if (size_ == queue_.size()) {  // full: drop the oldest
        head_ = (head_ + 1) % queue_.size();
        --size_;
        overflows_.fetch_add(1);
      }
      Received<Value>& slot = queue_[(head_ + size_) % queue_.size()];
      slot.value = std::move(value);
      slot.receive_ns = receive_ns;
      ++size_;
    }
    own_.notify();
    if (notifier_ != nullptr) notifier_->notify();
  }

  Participant& participant_;
  Listener listener_;
  Notifier* notifier_;
  Notifier own_;
  std::optional<ContentFilter> filter_;
  std::mutex mutex_;
  std::vector<Received<Value>> queue_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::atomic<std::uint64_t> overflows_{0};
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace jointnet::dds
