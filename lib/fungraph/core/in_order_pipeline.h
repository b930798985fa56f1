#pragma once
// Items 0 .. n-1 through a parallel stage and then, strictly in index order, a sequential one that
// runs while later items are still in the parallel stage: at most `in_flight` items exist at once
// (memory), and the sequential stage sees the same order with 1 or N threads (determinism).

#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <cstddef>
#include <type_traits>

namespace fungraph {

// process(i) -> T on any thread; consume(T) on one thread at a time, in order of i.
template <class Process, class Consume>
void RunInOrderPipeline(size_t n, size_t in_flight, Process&& process, Consume&& consume) {
  using T = std::invoke_result_t<Process&, size_t>;
  size_t next = 0;
  tbb::parallel_pipeline(std::max<size_t>(1, in_flight),
                         tbb::make_filter<void, size_t>(tbb::filter_mode::serial_in_order,
                                                        [&](tbb::flow_control& fc) -> size_t {
                                                          if (next == n) fc.stop();
                                                          return next++;
                                                        }) &
                             tbb::make_filter<size_t, T>(tbb::filter_mode::parallel,
                                                         [&](size_t i) { return process(i); }) &
                             tbb::make_filter<T, void>(tbb::filter_mode::serial_in_order,
                                                       [&](T item) { consume(std::move(item)); }));
}

}  // namespace fungraph
