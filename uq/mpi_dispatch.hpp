#pragma once
// Studies over MPI (design/SCALE.md, sections 1 and 4). Under `mpirun -n K demcal ...`, rank 0
// runs the command as usual and stays the run database's only writer (SQLite must not be opened
// from other hosts); ranks 1..K-1 open no file and only simulate the runs rank 0 hands them, one at
// a time as they free up (a dedicated dynamic scheduler, Dakota's pattern). Results go back to rank
// 0 as bytes (run_message.hpp), so a study's outputs are those of the threaded run.
//
// Faults: Open MPI 4.1 ends the whole job when a rank dies. What rank 0 committed stays (curve file,
// then row); rerunning the same command simulates only what is missing.
//
// Without DEMCAL_MPI (mpi_dispatch_none.cpp), or when the process was not started by mpirun, there
// are no workers and studies use the thread pool.
#include <cstddef>
#include <memory>
#include <vector>

#include "run_message.hpp"

namespace demcal {

// One per process, first thing in main. Initialises MPI only when mpirun started the process.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();  // rank 0 collects runs still out, then releases the workers; every rank finalises
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  bool is_worker() const { return rank_ > 0; }

 private:
  int rank_ = 0, size_ = 1;
  bool initialised_ = false;
};

// Ranks 1..K-1: serve tasks until rank 0 releases them. Returns the process's exit status.
int serve_as_mpi_worker();

// How many MPI workers rank 0 may hand runs to: 0 without MPI or under one rank.
int mpi_workers();

// Rank 0's scheduler over the given tasks, handed out in their order.
class MpiDispatch {
 public:
  explicit MpiDispatch(std::vector<WireTask> tasks);
  ~MpiDispatch();
  struct Returned {
    size_t task = 0;  // index into the tasks
    WireResult result;
    bool skipped = false;  // never handed out: the study was stopping
  };
  // The next run a worker returns; that worker then gets the next task, unless stopping. Once
  // stopping, tasks not yet handed out come back as skipped. Call it once per task.
  Returned next(bool stopping);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace demcal
