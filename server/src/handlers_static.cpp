// The dashboard's files (GET /{*path}): web/dist, or a placeholder page when
// the dashboard is not built. Client-side routes get index.html.
#include "handler_util.hpp"
#include "handlers.hpp"

#include <fstream>
#include <map>
#include <sstream>

namespace rl::server {

namespace {

std::string builtinPage() {
  return R"(<!doctype html><html><head><meta charset="utf-8"><title>RobustLab</title></head>
<body style="font-family:sans-serif;max-width:40em;margin:3em auto">
<h1>RobustLab</h1><p>The dashboard is not built. Build it with <code>cd web &amp;&amp; npm ci &amp;&amp; npm run build</code>
or start labd with <code>--web DIR</code>.</p>
<p>The API answers under <a href="/api/health">/api/health</a>, <a href="/api/scenarios">/api/scenarios</a>,
<a href="/api/controllers">/api/controllers</a> and <a href="/api/runs">/api/runs</a>.</p></body></html>
)";
}

std::string mimeOf(const std::filesystem::path& p) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"}, {".svg", "image/svg+xml"}, {".png", "image/png"},
      {".ico", "image/x-icon"}, {".woff2", "font/woff2"}, {".woff", "font/woff"},
      {".map", "application/json"}, {".txt", "text/plain; charset=utf-8"}, {".wasm", "application/wasm"}};
  auto it = types.find(p.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

}  // namespace

Response getStaticFile(ApiServices& svc, RouteContext& ctx) {
  const std::string& path = ctx.path;
  // No traversal: every segment must be a plain name.
  for (const auto& seg : splitPath(path))
    if (seg == ".." || seg == "." || seg.find('\\') != std::string::npos || seg.find('\0') != std::string::npos)
      throw ApiError(400, "bad_request", "path segments '.' and '..' are not allowed");
  Response r;
  std::error_code ec;
  if (svc.webDir.empty() || !std::filesystem::is_directory(svc.webDir, ec)) {
    if (path == "/" || path == "/index.html") {
      r.contentType = "text/html; charset=utf-8";
      r.body = builtinPage();
      return r;
    }
    throw ApiError(404, "not_found", "no such file " + path + " (the dashboard is not built)");
  }
  std::filesystem::path file = svc.webDir / std::filesystem::path(path).relative_path();
  if (path.empty() || path.back() == '/') file /= "index.html";
  if (!std::filesystem::is_regular_file(file, ec)) {
    // Client-side routes (no extension) get the app's index.html.
    if (std::filesystem::path(path).extension().empty()) file = svc.webDir / "index.html";
    else throw ApiError(404, "not_found", "no such file " + path);
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ApiError(404, "not_found", "no such file " + path);
  std::ostringstream os;
  os << in.rdbuf();
  r.body = os.str();
  r.contentType = mimeOf(file);
  if (path.rfind("/assets/", 0) == 0) r.headers.emplace_back("Cache-Control", "public, max-age=31536000, immutable");
  return r;
}

}  // namespace rl::server
