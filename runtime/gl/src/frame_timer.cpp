#include "prt/frame_timer.h"

#include <glad/gl.h>

#include <stdexcept>

namespace prt {

FrameTimer::~FrameTimer() {
  for (const Pending& p : pending_) glDeleteQueries(1, &p.query);
  if (!idle_.empty()) glDeleteQueries(GLsizei(idle_.size()), idle_.data());
}

void FrameTimer::begin(std::int64_t frame) {
  if (open_) end();  // a frame that threw between begin and end: its time still counts
  unsigned query = 0;
  if (idle_.empty()) {
    glCreateQueries(GL_TIME_ELAPSED, 1, &query);
  } else {
    query = idle_.back();
    idle_.pop_back();
  }
  glBeginQuery(GL_TIME_ELAPSED, query);
  pending_.push_back({query, frame});
  open_ = true;
}

void FrameTimer::end() {
  if (!open_) throw std::logic_error("FrameTimer::end: no query was begun");
  glEndQuery(GL_TIME_ELAPSED);
  open_ = false;
}

void FrameTimer::poll(bool finished) {
  // queries complete in submission order, so the first one not yet available ends the scan
  while (!pending_.empty() && !(open_ && pending_.size() == 1)) {
    const Pending front = pending_.front();
    if (!finished) {
      GLuint available = GL_FALSE;
      glGetQueryObjectuiv(front.query, GL_QUERY_RESULT_AVAILABLE, &available);
      if (!available) break;
    }
    GLuint64 elapsed = 0;
    glGetQueryObjectui64v(front.query, GL_QUERY_RESULT, &elapsed);
    latest_ = {front.frame, double(elapsed) / 1000.0};
    if (completed_.size() == kKeptSamples) completed_.erase(completed_.begin(), completed_.begin() + kKeptSamples / 2);
    completed_.push_back(latest_);
    idle_.push_back(front.query);
    pending_.pop_front();
  }
}

std::vector<GpuFrameTime> FrameTimer::take_completed() {
  std::vector<GpuFrameTime> taken;
  taken.swap(completed_);
  return taken;
}

}  // namespace prt
