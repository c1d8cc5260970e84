#pragma once
// Channels carry data between tasks. Each has one writer; readers get the value, its
// version (how many times it was written; 0 = never) and the capture timestamp of the
// sample it came from, so any task can know the age of its data.

#include <cstdint>
#include <string>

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

class ChannelBase {
 public:
  ChannelBase(std::string name, std::size_t index) : name_(std::move(name)), index_(index) {}
  virtual ~ChannelBase() = default;
  ChannelBase(const ChannelBase&) = delete;
  ChannelBase& operator=(const ChannelBase&) = delete;

  const std::string& name() const { return name_; }
  std::size_t index() const { return index_; }

 private:
  std::string name_;
  std::size_t index_;
};

template <ChannelValue T>
class Channel final : public ChannelBase {
 public:
  using ChannelBase::ChannelBase;
  // The current sample, for monitors outside the schedule (not traced, not ordered).
  const Sample<T>& peek() const { return sample_; }

 private:
  friend class Executive;
  template <ChannelValue U> friend class Reader;
  template <ChannelValue U> friend class Writer;
  Sample<T> sample_;
};

// The read end a task was given when it declared the read. Reads are traced.
template <ChannelValue T>
class Reader {
 public:
  Reader() = default;
  const Sample<T>& read() const;
  bool bound() const { return channel_ != nullptr; }

 private:
  friend class Executive;
  Reader(Executive* exec, Channel<T>* channel, std::size_t task) : exec_(exec), channel_(channel), task_(task) {}
  Executive* exec_ = nullptr;
  Channel<T>* channel_ = nullptr;
  std::size_t task_ = 0;
};

// The write end; only the task that declared it may hold one. Writes are traced.
template <ChannelValue T>
class Writer {
 public:
  Writer() = default;
  void write(const T& value, hal::Timestamp capture_stamp);
  bool bound() const { return channel_ != nullptr; }

 private:
  friend class Executive;
  Writer(Executive* exec, Channel<T>* channel, std::size_t task) : exec_(exec), channel_(channel), task_(task) {}
  Executive* exec_ = nullptr;
  Channel<T>* channel_ = nullptr;
  std::size_t task_ = 0;
};

}  // namespace touchline::executive
