// The GL's own clock for frames drawn back to back: a GL_TIME_ELAPSED query a frame, read
// when its result is available and never waited for.
//
// A frame's query is complete only once the GPU has drawn that frame, which on a GPU is a
// frame or two after the CPU submitted it. Reading GL_QUERY_RESULT before then stalls the CPU
// until the GPU catches up, so a renderer that reads its own frame's query serialises the
// two and measures the serialised frame. Here every frame in flight has its own query
// object (a pool that grows when all are pending, so nothing is lost or reused early), and
// poll() reads, oldest first, only those whose GL_QUERY_RESULT_AVAILABLE is set. With two
// or three frames in flight the pool settles at three or four objects: the double (or
// triple) buffering the GL's timer needs.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

namespace prt {

struct GpuFrameTime {
  std::int64_t frame;   // the renderer's frame number the query measured
  double microseconds;  // GL_TIME_ELAPSED between begin() and end()
};

class FrameTimer {
 public:
  FrameTimer() = default;
  ~FrameTimer();  // a GL context must be current
  FrameTimer(const FrameTimer&) = delete;
  FrameTimer& operator=(const FrameTimer&) = delete;

  void begin(std::int64_t frame);
  void end();
  // Reads the completed queries, oldest first, without waiting. After glFinish every query
  // has completed; `finished` then reads them all (GL_QUERY_RESULT, which cannot stall).
  void poll(bool finished = false);
  // The newest frame measured so far (frame -1 before any).
  const GpuFrameTime& latest() const { return latest_; }
  // The frames measured since the last call, in frame order.
  std::vector<GpuFrameTime> take_completed();
  std::size_t pending() const { return pending_.size(); }

 private:
  struct Pending {
    unsigned query;
    std::int64_t frame;
  };
  // Kept when nobody takes them (a renderer drawn for images, never benchmarked): the
  // newest this many.
  static constexpr std::size_t kKeptSamples = 4096;
  std::deque<Pending> pending_;
  std::vector<unsigned> idle_;  // query objects whose result has been read
  std::vector<GpuFrameTime> completed_;
  GpuFrameTime latest_{-1, 0.0};
  bool open_ = false;
};

}  // namespace prt
