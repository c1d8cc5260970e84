#pragma once
// Channels carry data between tasks under logical execution time (LET).
//
// Each channel has one writer. The writer's value goes first into the channel's
// working buffer, which readers in the writer's own rate group see at once (they run
// after it in the same release). Other rate groups see it only when the executive
// publishes it, at the writer's deadline (its next release), and a reader in another
// group reads a copy latched at its own release. So what a task reads is fixed at its
// release, whichever thread it runs in and however long it takes.
//
// A reader gets the value, its version (how many times it was written; 0 = never) and
// the capture timestamp of the sample it came from, so any task knows its data's age.

#include <cstdint>
#include <string>
#include <vector>

#include "touchline/executive/trace_hash.hpp"
#include "touchline/hal/time.hpp"

namespace touchline::executive {

class Executive;

template <class T>
struct Sample {
  T value{};
  std::uint64_t version = 0;
  hal::Timestamp stamp;  // capture time of the data the value was computed from

  bool written() const { return version != 0; }
};

// Where one declared read or write of a task is bound; filled in by Executive::load().
struct ChannelBinding {
  std::size_t task = 0;
  std::size_t channel = 0;
  int latch = -1;                                 // reads: -1 = the writer's buffer (same group)
  TraceHasher* trace = nullptr;                   // the rate group's trace
  const std::uint64_t* release_tick = nullptr;    // the rate group's current release
};

class ChannelBase {
 public:
  ChannelBase(std::string name, std::size_t index) : name_(std::move(name)), index_(index) {}
  virtual ~ChannelBase() = default;
  ChannelBase(const ChannelBase&) = delete;
  ChannelBase& operator=(const ChannelBase&) = delete;

  const std::string& name() const { return name_; }
  std::size_t index() const { return index_; }

 private:
  friend class Executive;
  virtual void publish() = 0;                 // working buffer -> published
  virtual void latch(std::size_t slot) = 0;   // published -> a reader group's copy
  virtual void allocate_latches(std::size_t count) = 0;

  std::string name_;
  std::size_t index_;
};

template <ChannelValue T>
class Channel final : public ChannelBase {
 public:
  using ChannelBase::ChannelBase;
  // The published sample, for monitors on the tick thread outside the schedule (not
  // traced). Safe to call between ticks whatever thread the writer runs in.
  const Sample<T>& peek() const { return published_; }

 private:
  friend class Executive;
  template <ChannelValue U> friend class Reader;
  template <ChannelValue U> friend class Writer;
  void publish() override { published_ = working_; }
  void latch(std::size_t slot) override { latches_[slot] = published_; }
  void allocate_latches(std::size_t count) override { latches_.assign(count, Sample<T>{}); }

  Sample<T> working_;
  Sample<T> published_;
  std::vector<Sample<T>> latches_;  // one per reading rate group, sized at load
};

// The read end a task was given when it declared the read. Reads are traced.
template <ChannelValue T>
class Reader {
 public:
  Reader() = default;
  const Sample<T>& read() const {
    const Sample<T>& s = binding_->latch < 0 ? channel_->working_
                                             : channel_->latches_[static_cast<std::size_t>(binding_->latch)];
    TraceHasher& h = *binding_->trace;
    hash_append(h, *binding_->release_tick);
    hash_append(h, binding_->task);
    hash_append(h, binding_->channel);
    hash_append(h, s.version);
    return s;
  }
  bool bound() const { return channel_ != nullptr; }

 private:
  friend class Executive;
  Reader(Channel<T>* channel, const ChannelBinding* binding) : channel_(channel), binding_(binding) {}
  Channel<T>* channel_ = nullptr;
  const ChannelBinding* binding_ = nullptr;
};

// The write end; only the task that declared it holds one. Writes are traced.
template <ChannelValue T>
class Writer {
 public:
  Writer() = default;
  void write(const T& value, hal::Timestamp capture_stamp) {
    auto& s = channel_->working_;
    s.value = value;
    s.stamp = capture_stamp;
    ++s.version;
    TraceHasher& h = *binding_->trace;
    hash_append(h, *binding_->release_tick);
    hash_append(h, binding_->task);
    hash_append(h, binding_->channel);
    hash_append(h, s.version);
    h.add_time(s.stamp);
    hash_append(h, s.value);
  }
  bool bound() const { return channel_ != nullptr; }

 private:
  friend class Executive;
  Writer(Channel<T>* channel, const ChannelBinding* binding) : channel_(channel), binding_(binding) {}
  Channel<T>* channel_ = nullptr;
  const ChannelBinding* binding_ = nullptr;
};

}  // namespace touchline::executive
