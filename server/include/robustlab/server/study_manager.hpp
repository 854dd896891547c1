// The studies of labd (POST /api/studies, docs/api.md "Studies"): a study
// sent over the API is validated like a study file (studies/study.hpp), its
// row opened in the database at once (so it has an id and can be resumed),
// and then run by the study runner (studies/runner.hpp) on a pool of its own:
// `concurrent` studies at a time, each on `jobs` threads, at a lower
// scheduling priority than the request workers, the live runs and the
// streams, so a long study never makes the dashboard or a live run wait.
// Studies past the running ones wait in a bounded queue; past that: 503.
//
// Progress goes to the WebSocket clients of /ws/studies/{id}: a frame on
// subscribing, then about ten a second while it runs (a client that has not
// written the previous ones is skipped: each frame is the whole state), and an
// "end" frame, after which the stream closes:
//   {"type": "progress" | "end", "study": id, "name", "status": queued | running
//    | complete | interrupted | failed, "done", "total", "ran", "rate", "eta",
//    "elapsed", "infeasible", "diverged", "error"?}
// A study's stored rows are its state: cancelling keeps what has finished,
// and sending the same study again resumes it.
#pragma once

#include "robustlab/db/database.hpp"
#include "robustlab/lab/scenario.hpp"
#include "robustlab/server/run_manager.hpp"
#include "robustlab/server/worker_pool.hpp"
#include "robustlab/studies/runner.hpp"
#include "robustlab/studies/study.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace rl::server {

struct StudyLimits {
  int concurrent = 1;                 // studies running at once
  int queued = 8;                     // studies waiting beyond those
  int jobs = 0;                       // threads per study (0: one per core)
  long long maxRuns = 1'000'000;      // runs in one study's design
  int niceness = 10;                  // added to the study threads' nice value
  int subscriberFrames = 4;           // frames a client may have unwritten before it is skipped
};

class StudyManager {
 public:
  StudyManager(const lab::ScenarioLibrary& lib, db::Database& db, StudyLimits limits = {});
  ~StudyManager();
  StudyManager(const StudyManager&) = delete;
  StudyManager& operator=(const StudyManager&) = delete;

  // Validates the study and queues it. `replace`: discard the stored results
  // of a study of the same id with another definition (else 409). `jobs`: 0
  // for the default, capped at the limit. Returns the study's state (as
  // state()). Throws studies::StudyError (400), ApiError (409, 503), DbError.
  nlohmann::json start(const nlohmann::json& spec, bool replace, int jobs);

  // The live state of a study this labd runs or queues ({type: "progress", ...}),
  // or nullopt when it is not live (then the database tells).
  std::optional<nlohmann::json> progress(long long id);
  // Live ids, to mark in listings.
  std::vector<long long> liveIds();

  // Asks a live study to stop after its runs under way (their results are
  // kept); a queued one is taken off the queue. False when it is not live.
  bool cancel(long long id);

  // Subscribes to a study's progress; a study that is not live gets one "end"
  // frame from the database. False if there is no such study.
  bool subscribe(long long id, std::shared_ptr<Subscriber> sub);
  // Whether a study of this id exists (live or stored).
  bool exists(long long id);

  // Stops every study (their finished runs are kept) and joins the threads.
  void shutdown();

  const StudyLimits& limits() const { return limits_; }

 private:
  struct Live {
    long long id = 0;
    std::string name;
    studies::Study study;
    int jobs = 1;
    std::atomic<bool> stop{false};
    std::mutex mutex;  // below
    std::string status = "queued";
    studies::Progress progress;
    std::string error;
    std::vector<std::shared_ptr<Subscriber>> subs;
  };

  void execute(const std::shared_ptr<Live>& s);
  static nlohmann::json frameOf(const Live& s, const char* type);
  void broadcast(Live& s, const char* type, bool finish);

  const lab::ScenarioLibrary& lib_;
  db::Database& db_;
  StudyLimits limits_;
  std::mutex mutex_;
  std::map<long long, std::shared_ptr<Live>> live_;
  bool stopping_ = false;
  WorkerPool pool_;
};

}  // namespace rl::server
