#include "chunked_build.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include <omp.h>

namespace cgopt::detail {

void size_for_build(Transitions& T, std::int64_t nodes, int columns, const BuildOptions& options) {
  const std::int64_t first = options.first_node, end = options.end_node < 0 ? nodes : options.end_node;
  // Whole chunks: each end a multiple of the chunk size or the node count.
  auto chunk_edge = [&](std::int64_t k) { return k % kBuildChunkNodes == 0 || k == nodes; };
  if (first < 0 || end > nodes || first > end || !chunk_edge(first) || !chunk_edge(end))
    throw std::invalid_argument("build: the node range [" + std::to_string(first) + ", " +
                                std::to_string(end) + ") must lie in [0, " + std::to_string(nodes) +
                                ") and be whole chunks of " + std::to_string(kBuildChunkNodes) + " nodes");
  T.resize(nodes, columns, first, end);
}

ChunkedBuild::ChunkedBuild(Transitions& T, const BuildOptions& options, BuildReport& report)
    : T_(T), options_(options), report_(report), nodes_(T.num_nodes), first_(T.first_node), end_(T.end_node) {
  if (options.threads < 0 || options.threads > kMaxThreads)
    throw std::invalid_argument("build: threads must be in [0, " + std::to_string(kMaxThreads) +
                                "] (0: all cores), got " + std::to_string(options.threads));
  if (!(options.progress_interval >= 0.0) || !(options.checkpoint_interval >= 0.0) ||
      !(options.first_checkpoint_interval >= 0.0))
    throw std::invalid_argument(
        "build: progress_interval, checkpoint_interval and first_checkpoint_interval must be >= 0 s");
  // The checkpoint: rows it holds are taken as they are; a checkpoint that cannot be written
  // only costs the ability to resume.
  std::vector<std::uint8_t> done(static_cast<std::size_t>(nodes_), 0);
  if (!options.checkpoint_path.empty()) {
    try {
      checkpoint_ = std::make_unique<BuildCheckpoint>(options.checkpoint_path, T, done, report.checkpoint);
    } catch (const std::exception& e) {
      checkpoint_.reset();
      T.resize(nodes_, T.num_actions, first_, end_);
      done.assign(static_cast<std::size_t>(nodes_), 0);
      report.checkpoint = std::string("checkpoint disabled: ") + e.what();
    }
    say(report.checkpoint);
  }
  checkpointing_ = checkpoint_ != nullptr;
  // Chunks with a node still to build (a partly done chunk is built again: same rows).
  for (std::int64_t k0 = first_; k0 < end_; k0 += kBuildChunkNodes) {
    const std::int64_t k1 = std::min(end_, k0 + kBuildChunkNodes);
    bool complete = true;
    for (std::int64_t k = k0; k < k1; ++k) complete = complete && done[k];
    if (complete) {
      report.resumed_nodes += k1 - k0;
    } else {
      todo_.push_back(k0 / kBuildChunkNodes);
    }
  }
}

ChunkedBuild::~ChunkedBuild() = default;

void ChunkedBuild::say(const std::string& message) const {
  if (options_.log && !message.empty()) options_.log(message);
}

void ChunkedBuild::write_finished() {
  if (!checkpointing_.load()) return;
  std::vector<std::int64_t> batch;
#pragma omp critical(cgopt_build_finished)
  batch.swap(finished_);
  try {
    for (std::int64_t c : batch) {
      const std::int64_t k0 = c * kBuildChunkNodes;
      const std::int64_t count = std::min(kBuildChunkNodes, nodes_ - k0);
      checkpoint_->append(T_, k0, count);
      ++records_;
      nodes_written_ += count;
    }
  } catch (const std::exception& e) {
    checkpoint_error_ = e.what();
    checkpointing_ = false;
  }
}

void ChunkedBuild::run(int threads, const std::function<void(int, std::int64_t)>& build_node) {
  const int A = T_.num_actions;
  const std::int64_t total = (end_ - first_) * A;
  const auto n_todo = static_cast<std::int64_t>(todo_.size());
  std::atomic<std::int64_t> rows_done{report_.resumed_nodes * A};
  std::atomic<bool> stop{false};
  auto last_report = std::chrono::steady_clock::now();
  auto last_checkpoint = last_report;
  // The first writes come sooner: after first_checkpoint_interval, then at doubling intervals up to
  // checkpoint_interval, so that a build killed early loses at most about half its time so far.
  double checkpoint_wait = std::min(options_.first_checkpoint_interval, options_.checkpoint_interval);

#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num();
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t ci = 0; ci < n_todo; ++ci) {
      if (stop.load(std::memory_order_relaxed)) continue;
      try {
        const std::int64_t k0 = todo_[ci] * kBuildChunkNodes;
        const std::int64_t k1 = std::min(end_, k0 + kBuildChunkNodes);
        for (std::int64_t k = k0; k < k1; ++k) build_node(tid, k);
        const std::int64_t now_done = rows_done.fetch_add((k1 - k0) * A) + (k1 - k0) * A;
        if (checkpointing_.load(std::memory_order_relaxed)) {
#pragma omp critical(cgopt_build_finished)
          finished_.push_back(todo_[ci]);
        }
        if (tid == 0) {
          const auto now = std::chrono::steady_clock::now();
          if (options_.progress &&
              std::chrono::duration<double>(now - last_report).count() >= options_.progress_interval) {
            last_report = now;
            if (!options_.progress(now_done, total)) {
              cancelled_ = true;
              stop = true;
            }
          }
          if (std::chrono::duration<double>(now - last_checkpoint).count() >= checkpoint_wait) {
            last_checkpoint = now;
            write_finished();
            checkpoint_wait = std::min(2.0 * checkpoint_wait, options_.checkpoint_interval);
          }
          if (options_.after_chunk && !stop.load() &&
              !options_.after_chunk(rows_done.load() / A - report_.resumed_nodes, records_)) {
            cancelled_ = true;
            stop = true;
          }
        }
      } catch (...) {
#pragma omp critical(cgopt_build_error)
        if (!error_) error_ = std::current_exception();
        stop = true;
      }
    }
  }
  write_finished();  // the rest, also after a cancel or an error
  report_.checkpoint_records = records_;
  if (checkpoint_) report_.checkpoint_nodes = report_.resumed_nodes + nodes_written_;
  report_.built_nodes = rows_done.load() / A - report_.resumed_nodes;
  if (!checkpoint_error_.empty()) {
    report_.checkpoint += "; checkpoint writes stopped: " + checkpoint_error_;
    say("checkpoint writes stopped: " + checkpoint_error_);
  }
}

void ChunkedBuild::finish() {
  if (error_) std::rethrow_exception(error_);
  if (cancelled_) {
    std::string what = "transition build stopped by request";
    if (report_.checkpoint_nodes > 0)
      what += "; " + std::to_string(report_.checkpoint_nodes) + " of " + std::to_string(end_ - first_) +
              " nodes are saved in the checkpoint " + checkpoint_->path();
    throw BuildCancelled(what);
  }
  const std::int64_t total = (end_ - first_) * T_.num_actions;
  if (options_.progress) options_.progress(total, total);
  if (checkpoint_ && options_.remove_checkpoint) checkpoint_->remove();
}

}  // namespace cgopt::detail
