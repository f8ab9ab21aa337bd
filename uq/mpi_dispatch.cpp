#include "mpi_dispatch.hpp"

#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <thread>

namespace demcal {

namespace {

constexpr int kTagTask = 1, kTagResult = 2, kTagStop = 3;

int g_rank = 0, g_size = 1;
long g_in_flight = 0;  // tasks handed out whose results rank 0 has not received

// Waits for a message without spinning a core (an idle worker or scheduler must leave the cores
// to the runs): Open MPI's blocking receive polls at full speed.
MPI_Status wait_for_message(int source) {
  MPI_Status st;
  for (int flag = 0;;) {
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) return st;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

std::vector<char> receive(const MPI_Status& st) {
  int count = 0;
  MPI_Get_count(&st, MPI_CHAR, &count);
  std::vector<char> bytes(static_cast<size_t>(count));
  MPI_Recv(bytes.data(), count, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return bytes;
}

void send(const std::vector<char>& bytes, int dest, int tag) {
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

// mpirun (Open MPI, or a PMI launcher) sets these; a plain start of the program does not.
bool started_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK");
}

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!started_by_mpirun()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);  // MPI from the main thread only
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  g_rank = rank_, g_size = size_;
}

MpiSession::~MpiSession() {
  if (!initialised_) return;
  if (rank_ == 0) {
    // A study that ended early (an error) may have runs out: take them, so no worker blocks on its send.
    for (; g_in_flight > 0; --g_in_flight) receive(wait_for_message(MPI_ANY_SOURCE));
    for (int w = 1; w < size_; ++w) send({}, w, kTagStop);
  }
  MPI_Finalize();
}

int mpi_workers() { return g_rank == 0 ? g_size - 1 : 0; }

int serve_as_mpi_worker() {
  for (;;) {
    const MPI_Status st = wait_for_message(0);
    const std::vector<char> bytes = receive(st);
    if (st.MPI_TAG == kTagStop) return 0;
    WireResult r;
    try {
      r = run_wire_task(decode_task(bytes));
    } catch (const std::exception& e) {  // a malformed task: say so rather than die
      r.error = std::string("worker rank ") + std::to_string(g_rank) + ": " + e.what();
    }
    send(encode_result(r), 0, kTagResult);
  }
}

struct MpiDispatch::Impl {
  std::vector<WireTask> tasks;
  size_t next_task = 0;
  std::vector<int> idle;           // worker ranks without a task
  std::vector<long> task_of_rank;  // by rank: the task it holds, or -1
  void hand_out() {
    while (!idle.empty() && next_task < tasks.size()) {
      const int w = idle.back();
      idle.pop_back();
      task_of_rank[w] = static_cast<long>(next_task);
      send(encode_task(tasks[next_task++]), w, kTagTask);
      ++g_in_flight;
    }
  }
};

MpiDispatch::MpiDispatch(std::vector<WireTask> tasks) : impl_(std::make_unique<Impl>()) {
  if (mpi_workers() < 1) throw std::logic_error("MpiDispatch without MPI workers");
  impl_->tasks = std::move(tasks);
  impl_->task_of_rank.assign(static_cast<size_t>(g_size), -1);
  for (int w = g_size - 1; w >= 1; --w) impl_->idle.push_back(w);  // rank 1 first
  impl_->hand_out();
}

MpiDispatch::~MpiDispatch() = default;

MpiDispatch::Returned MpiDispatch::next(bool stopping) {
  Impl& d = *impl_;
  Returned out;
  if (stopping && d.next_task < d.tasks.size()) {
    out.task = d.next_task++;
    out.skipped = true;
    return out;
  }
  if (g_in_flight == 0) throw std::logic_error("MpiDispatch::next called more often than there are tasks");
  const MPI_Status st = wait_for_message(MPI_ANY_SOURCE);
  const std::vector<char> bytes = receive(st);
  --g_in_flight;
  const int w = st.MPI_SOURCE;
  if (st.MPI_TAG != kTagResult || d.task_of_rank[w] < 0)
    throw std::runtime_error("MPI: unexpected message from rank " + std::to_string(w));
  out.task = static_cast<size_t>(d.task_of_rank[w]);
  d.task_of_rank[w] = -1;
  try {
    out.result = decode_result(bytes);
  } catch (const std::exception& e) {
    out.result.error = std::string("from worker rank ") + std::to_string(w) + ": " + e.what();
  }
  d.idle.push_back(w);
  if (!stopping) d.hand_out();
  return out;
}

}  // namespace demcal
