// Worker threads of the baker and the Monte Carlo reference (one TBB task arena each).
#pragma once

#include <tbb/task_arena.h>

namespace prt::raytrace {

// 0 means every core. More than this is refused: a task arena that large exhausts the
// process's threads and has crashed at exit (--jobs 100000).
inline constexpr int kMaxThreads = 1024;

inline int arena_concurrency(int threads) { return threads > 0 ? threads : tbb::task_arena::automatic; }

}  // namespace prt::raytrace
