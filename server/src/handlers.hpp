// The handlers of the route table (server/src/routes.cpp), one file per area.
#pragma once

#include "robustlab/server/api.hpp"

namespace rl::server {

// handlers_catalogue.cpp
Response getHealth(ApiServices& svc, RouteContext& ctx);
Response getScenarios(ApiServices& svc, RouteContext& ctx);
Response getControllers(ApiServices& svc, RouteContext& ctx);
Response postConditions(ApiServices& svc, RouteContext& ctx);
Response getMetricDefinitions(ApiServices& svc, RouteContext& ctx);

// handlers_runs.cpp
Response postRun(ApiServices& svc, RouteContext& ctx);
Response listRuns(ApiServices& svc, RouteContext& ctx);
Response getRun(ApiServices& svc, RouteContext& ctx);
Response deleteRun(ApiServices& svc, RouteContext& ctx);
Response patchRunParams(ApiServices& svc, RouteContext& ctx);
Response postRunStop(ApiServices& svc, RouteContext& ctx);
Response postRunStore(ApiServices& svc, RouteContext& ctx);
Response postRunConditions(ApiServices& svc, RouteContext& ctx);

// handlers_series.cpp
Response getRunSeries(ApiServices& svc, RouteContext& ctx);
Response getRunCsv(ApiServices& svc, RouteContext& ctx);
Response getRunJson(ApiServices& svc, RouteContext& ctx);
Response getCompare(ApiServices& svc, RouteContext& ctx);

// handlers_reports.cpp
Response getRunReport(ApiServices& svc, RouteContext& ctx);
Response getRunReportPdf(ApiServices& svc, RouteContext& ctx);
Response getRunMat(ApiServices& svc, RouteContext& ctx);
Response getCompareReport(ApiServices& svc, RouteContext& ctx);
Response getCompareReportPdf(ApiServices& svc, RouteContext& ctx);

// handlers_hardware.cpp
Response getHardware(ApiServices& svc, RouteContext& ctx);
Response postHardwareEstop(ApiServices& svc, RouteContext& ctx);
// The hardware lease of a run and its client notifications (POST /api/runs with backend "hardware").
RunHooks hardwareHooks(ApiServices& svc, const lab::Experiment& experiment);

// handlers_runs.cpp (sharing)
Response patchRun(ApiServices& svc, RouteContext& ctx);
// The WebSocket route's row: GET /ws/runs/{id} without an upgrade (426).
Response getRunStream(ApiServices& svc, RouteContext& ctx);

// handlers_accounts.cpp
Response postLogin(ApiServices& svc, RouteContext& ctx);
Response postLogout(ApiServices& svc, RouteContext& ctx);
Response getMe(ApiServices& svc, RouteContext& ctx);
Response postMyPassword(ApiServices& svc, RouteContext& ctx);
Response listTokens(ApiServices& svc, RouteContext& ctx);
Response postToken(ApiServices& svc, RouteContext& ctx);
Response deleteToken(ApiServices& svc, RouteContext& ctx);
Response listUsers(ApiServices& svc, RouteContext& ctx);
Response postUser(ApiServices& svc, RouteContext& ctx);
Response getUser(ApiServices& svc, RouteContext& ctx);
Response patchUser(ApiServices& svc, RouteContext& ctx);
Response deleteUser(ApiServices& svc, RouteContext& ctx);
Response postUserPassword(ApiServices& svc, RouteContext& ctx);
Response listClasses(ApiServices& svc, RouteContext& ctx);
Response postClass(ApiServices& svc, RouteContext& ctx);

// handlers_camera.cpp
Response getCameraFrame(ApiServices& svc, RouteContext& ctx);
Response getCameraStatus(ApiServices& svc, RouteContext& ctx);

// handlers_audit.cpp
Response getAudit(ApiServices& svc, RouteContext& ctx);
Response getAuditCsv(ApiServices& svc, RouteContext& ctx);

// handlers_bookings.cpp
Response listSlots(ApiServices& svc, RouteContext& ctx);
Response postSlots(ApiServices& svc, RouteContext& ctx);
Response deleteSlot(ApiServices& svc, RouteContext& ctx);
Response postBooking(ApiServices& svc, RouteContext& ctx);
Response deleteBooking(ApiServices& svc, RouteContext& ctx);
Response postQueue(ApiServices& svc, RouteContext& ctx);
Response deleteQueue(ApiServices& svc, RouteContext& ctx);
// handlers_history.cpp
Response getHistory(ApiServices& svc, RouteContext& ctx);
Response getRunAnnotations(ApiServices& svc, RouteContext& ctx);
Response putRunAnnotations(ApiServices& svc, RouteContext& ctx);
Response getRobot(ApiServices& svc, RouteContext& ctx);

// handlers_exercises.cpp
Response getExercises(ApiServices& svc, RouteContext& ctx);
Response getExercise(ApiServices& svc, RouteContext& ctx);
Response postExerciseRun(ApiServices& svc, RouteContext& ctx);
Response postSubmission(ApiServices& svc, RouteContext& ctx);
Response listExerciseSubmissions(ApiServices& svc, RouteContext& ctx);
Response getSubmission(ApiServices& svc, RouteContext& ctx);
Response patchSubmission(ApiServices& svc, RouteContext& ctx);
Response postRegrade(ApiServices& svc, RouteContext& ctx);
Response getExercisePreview(ApiServices& svc, RouteContext& ctx);
Response getClassGrades(ApiServices& svc, RouteContext& ctx);
Response getClassGradesCsv(ApiServices& svc, RouteContext& ctx);

// handlers_studies.cpp
Response postStudy(ApiServices& svc, RouteContext& ctx);
Response listStudies(ApiServices& svc, RouteContext& ctx);
Response getStudy(ApiServices& svc, RouteContext& ctx);
Response getStudyRuns(ApiServices& svc, RouteContext& ctx);
Response getStudyRun(ApiServices& svc, RouteContext& ctx);
Response getStudyCsv(ApiServices& svc, RouteContext& ctx);
Response getStudyJson(ApiServices& svc, RouteContext& ctx);
Response postStudyCancel(ApiServices& svc, RouteContext& ctx);
Response deleteStudy(ApiServices& svc, RouteContext& ctx);
Response getStudyStream(ApiServices& svc, RouteContext& ctx);

// handlers_static.cpp
Response getStaticFile(ApiServices& svc, RouteContext& ctx);

}  // namespace rl::server
