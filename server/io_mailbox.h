// Work handed to the I/O threads by the other threads (a search's move, a
// worker's HTTP answer, a clock running out) without a lock the I/O threads
// also take.
//
// Posting to an Asio strand from another thread takes the strand's mutex and
// the io_context's scheduler mutex, which the I/O thread takes many times per
// message. The threads that post are the slow ones, at a lower OS priority
// (the AI's searches, the work pool): preempted while holding the scheduler
// mutex, such a thread left the I/O thread waiting until it ran again, a
// priority inversion of milliseconds (scheduler switch traces of the I/O
// thread under load put most of its waits on that mutex). Here a poster
// pushes onto a lock-free queue (Vyukov's intrusive MPSC queue) and, unless
// the I/O side is already due to look, writes an eventfd; the I/O thread that
// reads the eventfd runs what is queued, in the order it was pushed.
#pragma once

#include <sys/eventfd.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio/buffer.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>

namespace tabula::server {

// True on the server's I/O threads (set by Server::start as each begins).
inline thread_local bool on_io_thread = false;

class IoMailbox {
 public:
  using Job = std::function<void()>;

  explicit IoMailbox(boost::asio::io_context& io)
      : event_(io, make_eventfd()), head_(&stub_), tail_(&stub_) {}
  ~IoMailbox() {
    while (Node* node = pop()) delete node;  // what came after the I/O threads stopped
  }
  IoMailbox(const IoMailbox&) = delete;
  IoMailbox& operator=(const IoMailbox&) = delete;

  // Any thread: `job` runs on an I/O thread soon, after every job pushed before it.
  void post(Job job) {
    auto* node = new Node;
    node->job = std::move(job);
    Node* previous = head_.exchange(node, std::memory_order_acq_rel);
    previous->next.store(node, std::memory_order_release);
    // One wake-up for any number of jobs: the reader clears the flag before it drains.
    if (!wake_pending_.exchange(true, std::memory_order_acq_rel)) {
      const std::uint64_t one = 1;
      [[maybe_unused]] const auto written = ::write(event_.native_handle(), &one, sizeof one);
    }
  }

  // Starts reading the eventfd (before the I/O threads run).
  void start() { wait(); }
  // Stops reading it (the io_context is about to stop).
  void stop() {
    boost::system::error_code ignored;
    event_.cancel(ignored);
  }

 private:
  struct Node {
    std::atomic<Node*> next{nullptr};
    Job job;
  };

  static int make_eventfd() {
    const int fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (fd < 0) throw std::runtime_error("eventfd failed");
    return fd;
  }

  void wait() {
    event_.async_read_some(boost::asio::buffer(&counter_, sizeof counter_),
                           [this](boost::system::error_code ec, std::size_t) {
                             if (ec == boost::asio::error::operation_aborted) return;
                             drain();
                             wait();
                           });
  }

  void drain() {
    // Acquire: a push whose wake-up was skipped because of this flag is
    // complete and visible now; one that comes later writes the eventfd again.
    wake_pending_.exchange(false, std::memory_order_acq_rel);
    while (Node* node = pop()) {
      node->job();
      delete node;
    }
  }

  // The oldest node, or null when there is none (or its push has not linked
  // it yet: that pusher's wake-up comes after the link).
  Node* pop() {
    Node* tail = tail_;
    Node* next = tail->next.load(std::memory_order_acquire);
    if (tail == &stub_) {
      if (!next) return nullptr;
      tail_ = next;
      tail = next;
      next = next->next.load(std::memory_order_acquire);
    }
    if (next) {
      tail_ = next;
      return tail;
    }
    if (tail != head_.load(std::memory_order_acquire)) return nullptr;  // a push half done
    stub_.next.store(nullptr, std::memory_order_relaxed);
    Node* previous = head_.exchange(&stub_, std::memory_order_acq_rel);
    previous->next.store(&stub_, std::memory_order_release);
    next = tail->next.load(std::memory_order_acquire);
    if (next) {
      tail_ = next;
      return tail;
    }
    return nullptr;
  }

  boost::asio::posix::stream_descriptor event_;
  std::uint64_t counter_ = 0;
  Node stub_;
  std::atomic<Node*> head_;  // the newest node: pushers swap themselves in here
  Node* tail_;               // the oldest: only the draining I/O thread touches it
  std::atomic<bool> wake_pending_{false};
};

}  // namespace tabula::server
