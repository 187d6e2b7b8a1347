#include "view/page.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <stdexcept>

#include "view/viewer_bundle.h"

namespace cablepath {

bool HaveViewer() { return kViewerBundleBuilt; }

std::string NoViewerMessage() {
  return "the viewer page was not built: npm was not found when cablepath was built (install npm, e.g. by "
         "scripts/setup, and re-run cmake and the build)";
}

std::string Base64(const std::vector<unsigned char>& in) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out((in.size() + 2) / 3 * 4, '=');
  char* o = out.data();
  const unsigned char* p = in.data();
  const size_t whole = in.size() / 3 * 3;
  for (size_t i = 0; i < whole; i += 3, o += 4) {  // RFC 4648, Sec. 4: 3 bytes -> 4 characters
    const unsigned v = (unsigned{p[i]} << 16) | (unsigned{p[i + 1]} << 8) | p[i + 2];
    o[0] = kAlphabet[v >> 18];
    o[1] = kAlphabet[(v >> 12) & 63];
    o[2] = kAlphabet[(v >> 6) & 63];
    o[3] = kAlphabet[v & 63];
  }
  if (const size_t rest = in.size() - whole; rest > 0) {  // one or two bytes: padded with '='
    const unsigned v = (unsigned{p[whole]} << 16) | (rest == 2 ? unsigned{p[whole + 1]} << 8 : 0u);
    o[0] = kAlphabet[v >> 18];
    o[1] = kAlphabet[(v >> 12) & 63];
    if (rest == 2) o[2] = kAlphabet[(v >> 6) & 63];
  }
  return out;
}

namespace {

// Text safe inside <script> and HTML: no "</" that could close the element.
std::string ScriptSafe(std::string s) {
  for (size_t p = s.find("</"); p != std::string::npos; p = s.find("</", p + 2)) s.replace(p, 2, "<\\/");
  return s;
}

std::string HtmlText(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}

}  // namespace

std::string ViewerHtml(const std::string& title, const std::string& subtitle, const std::vector<PageMotion>& motions,
                       const PageStudy* study) {
  if (!HaveViewer()) throw std::runtime_error(NoViewerMessage());
  nlohmann::json data;
  data["title"] = title;
  data["subtitle"] = subtitle;
  data["motions"] = nlohmann::json::array();
  for (size_t i = 0; i < motions.size(); ++i) {
    const PageMotion& m = motions[i];
    nlohmann::json jm;
    jm["name"] = m.name;
    jm["motion"] = m.motion.empty() ? m.name : m.motion;
    jm["cable"] = m.cable;
    jm["glb"] = "cablepath-glb-" + std::to_string(i);
    jm["d3"] = m.d3;
    jm["has_best"] = m.has_best;
    jm["segments"] = nlohmann::json::array();
    for (const PageSegment& s : m.segments) {
      nlohmann::json js;
      js["name"] = s.name;
      js["d0"] = s.d0;
      js["d1"] = s.d1;
      js["d2"] = s.d2;
      js["reasons"] = nlohmann::json::array();
      for (const auto& [why, n] : s.reasons) js["reasons"].push_back({{"why", why}, {"n", n}});
      js["top"] = nlohmann::json::array();
      for (const PageCandidate& p : s.top)
        js["top"].push_back({{"index", p.index},
                             {"s", p.sub_segments},
                             {"configs", p.configs},
                             {"set", p.set},
                             {"survived", p.survived},
                             {"violated", p.violated}});
      jm["segments"].push_back(js);
    }
    data["motions"].push_back(jm);
  }
  if (study) data["study"] = {{"binary", study->binary}, {"scenario", study->scenario}};
  std::string html;
  html += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" + HtmlText(title) +
          "</title>\n<meta name=\"generator\" content=\"cablepath\">\n"
          "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline' "
          "'unsafe-eval'; style-src 'unsafe-inline'; img-src data: blob:; connect-src data: blob:\">\n"
          "</head><body>\n<div id=\"app\"></div>\n<script id=\"cablepath-data\" type=\"application/json\">" +
          ScriptSafe(data.dump()) + "</script>\n";
  for (size_t i = 0; i < motions.size(); ++i)
    html += "<script id=\"cablepath-glb-" + std::to_string(i) + "\" type=\"application/octet-stream\">" +
            Base64(motions[i].glb) + "</script>\n";
  html += "<script>" + ScriptSafe(kViewerBundle) + "</script>\n</body></html>\n";
  return html;
}

PageMotion StudyMotion(const Scenario& sc, const MotionResult& r, double duration, const std::string& cable,
                       std::vector<unsigned char> glb, int top) {
  PageMotion m;
  m.name = r.name;
  m.cable = cable;
  m.glb = std::move(glb);
  m.d3 = r.d3;
  m.has_best = r.best.has_value();
  const auto summaries = Summaries(sc, r, duration);
  for (size_t n = 0; n < r.segments.size(); ++n) {
    const SegmentResult& s = r.segments[n];
    PageSegment ps;
    ps.name = s.name;
    ps.d0 = s.d0;
    ps.d1 = s.d1;
    ps.d2 = s.d2;
    std::map<std::string, int> why;
    for (const PvRecord& pv : s.pvs)
      if (pv.done && !pv.in_d1) ++why[pv.violated];
    std::vector<std::pair<int, std::string>> ranked;
    for (const auto& [reason, k] : why) ranked.emplace_back(-k, reason);
    std::sort(ranked.begin(), ranked.end());
    for (const auto& [k, reason] : ranked) ps.reasons.emplace_back(reason, -k);
    // The closest few: the same order as the closest-candidate rule, one segment alone.
    std::vector<PvSummary> sorted = summaries[n];
    std::sort(sorted.begin(), sorted.end(), Closer);
    const SegmentSpec& spec = sc.segments[n];
    for (int i = 0; i < top && i < static_cast<int>(sorted.size()); ++i) {
      const PvSummary& p = sorted[i];
      PageCandidate c;
      c.index = p.index;
      c.sub_segments = spec.sub_segments[p.s_index];
      c.configs = sc.guides[spec.from].name + " #" + std::to_string(p.config_a) + ", " + sc.guides[spec.to].name +
                  " #" + std::to_string(p.config_b);
      c.set = p.in_d2 ? "D2" : p.in_d1 ? "D1" : "not in D1";
      c.survived = p.survived;
      c.violated = s.pvs[p.index].violated.empty() ? "none" : s.pvs[p.index].violated;
      ps.top.push_back(c);
    }
    m.segments.push_back(ps);
  }
  return m;
}

}  // namespace cablepath
