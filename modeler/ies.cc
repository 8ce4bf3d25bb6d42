#include "modeler/ies.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

namespace cellar {
namespace {

// The numbers after the TILT line, each with the line it is on.
struct Tokens {
  const std::string& name;
  std::vector<std::string> text;
  std::vector<int> line;
  size_t next = 0;
  int last_line = 0;

  Status Error(int at, const std::string& what) const {
    return Status::InvalidArgument(name + ":" + std::to_string(at) + ": " + what);
  }
  Status Number(const char* what, double* out) {
    if (next >= text.size()) {
      return Error(last_line, std::string("file ends before ") + what);
    }
    const std::string& t = text[next];
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
      return Error(line[next], std::string("'") + t + "' is not a number (" + what + ")");
    }
    ++next;
    *out = v;
    return Status::OK();
  }
  int LineOfPrevious() const { return next > 0 ? line[next - 1] : last_line; }
};

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

Status ParseIes(const std::string& text, const std::string& name, IesPhotometry* out) {
  *out = IesPhotometry();
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  bool tilt = false;
  out->format = "LM-63-1986";
  Tokens tok{name, {}, {}, 0, 0};
  while (std::getline(in, raw)) {
    ++line_no;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    if (!tilt) {
      const std::string l = Trim(raw);
      if (line_no == 1) {
        if (l.rfind("IESNA:LM-63-2002", 0) == 0) out->format = "LM-63-2002";
        else if (l.rfind("IESNA:LM-63-1995", 0) == 0) out->format = "LM-63-1995";
        else if (l.rfind("IESNA91", 0) == 0) out->format = "LM-63-1991";
        else if (l.rfind("IESNA", 0) == 0) {
          return Status::InvalidArgument(name + ":1: unknown format '" + l +
                                         "' (LM-63-1986, 1991, 1995 or 2002 read)");
        }
      }
      if (l.rfind("[LUMINAIRE]", 0) == 0) out->luminaire = Trim(l.substr(11));
      if (l.rfind("TILT=", 0) == 0 || l.rfind("TILT =", 0) == 0) {
        const std::string v = Trim(l.substr(l.find('=') + 1));
        if (v != "NONE") {
          return Status::InvalidArgument(name + ":" + std::to_string(line_no) + ": TILT=" + v +
                                         " is not supported (only TILT=NONE)");
        }
        tilt = true;
      }
      continue;
    }
    std::istringstream words(raw);
    std::string w;
    while (words >> w) {
      // Some writers separate values by commas as well as spaces.
      size_t start = 0;
      for (size_t i = 0; i <= w.size(); ++i) {
        if (i == w.size() || w[i] == ',') {
          if (i > start) {
            tok.text.push_back(w.substr(start, i - start));
            tok.line.push_back(line_no);
          }
          start = i + 1;
        }
      }
    }
  }
  tok.last_line = line_no;
  if (!tilt) {
    return Status::InvalidArgument(name + ":" + std::to_string(line_no) +
                                   ": no TILT= line (not an IES LM-63 file)");
  }
  double lamps, lumens, multiplier, nv, nh, type, units, width, length, height, ballast,
      ballast_lamp, watts;
  CELLAR_RETURN_IF_ERROR(tok.Number("the lamp count", &lamps));
  CELLAR_RETURN_IF_ERROR(tok.Number("the lumens per lamp", &lumens));
  CELLAR_RETURN_IF_ERROR(tok.Number("the candela multiplier", &multiplier));
  CELLAR_RETURN_IF_ERROR(tok.Number("the vertical angle count", &nv));
  const int nv_line = tok.LineOfPrevious();
  CELLAR_RETURN_IF_ERROR(tok.Number("the horizontal angle count", &nh));
  const int nh_line = tok.LineOfPrevious();
  CELLAR_RETURN_IF_ERROR(tok.Number("the photometric type", &type));
  const int type_line = tok.LineOfPrevious();
  CELLAR_RETURN_IF_ERROR(tok.Number("the units type", &units));
  CELLAR_RETURN_IF_ERROR(tok.Number("the width", &width));
  CELLAR_RETURN_IF_ERROR(tok.Number("the length", &length));
  CELLAR_RETURN_IF_ERROR(tok.Number("the height", &height));
  CELLAR_RETURN_IF_ERROR(tok.Number("the ballast factor", &ballast));
  CELLAR_RETURN_IF_ERROR(tok.Number("the ballast-lamp factor", &ballast_lamp));
  CELLAR_RETURN_IF_ERROR(tok.Number("the input watts", &watts));
  const int factors_line = tok.LineOfPrevious();
  if (!(nv >= 2 && nv <= IntensityTable::kMaxAngles && nv == std::floor(nv))) {
    return tok.Error(nv_line, "vertical angle count must be a whole number from 2 to 4096");
  }
  if (!(nh >= 1 && nh < IntensityTable::kMaxAngles && nh == std::floor(nh))) {
    return tok.Error(nh_line, "horizontal angle count must be a whole number from 1 to 4095");
  }
  if (type != 1) {
    return tok.Error(type_line, "photometric type " + Trim(tok.text[5]) +
                                    " is not supported (only type C, 1)");
  }
  if (!(multiplier > 0 && ballast > 0 && ballast_lamp > 0)) {
    return tok.Error(factors_line, "the candela multiplier and ballast factors must be > 0");
  }
  out->lamps = int(lamps);
  out->lumens_per_lamp = lumens;
  out->input_watts = watts;
  const size_t n_v = size_t(nv), n_h = size_t(nh);
  std::vector<double> v(n_v), h(n_h);
  for (size_t i = 0; i < n_v; ++i) {
    CELLAR_RETURN_IF_ERROR(tok.Number("every vertical angle", &v[i]));
    if (!(v[i] >= 0 && v[i] <= 180) || (i > 0 && !(v[i] > v[i - 1]))) {
      return tok.Error(tok.LineOfPrevious(),
                       "vertical angles must ascend strictly within [0, 180] (type C)");
    }
  }
  for (size_t i = 0; i < n_h; ++i) {
    CELLAR_RETURN_IF_ERROR(tok.Number("every horizontal angle", &h[i]));
    if (!(h[i] >= 0 && h[i] <= 360) || (i > 0 && !(h[i] > h[i - 1]))) {
      return tok.Error(tok.LineOfPrevious(),
                       "horizontal angles must ascend strictly within [0, 360]");
    }
  }
  const int h_line = tok.LineOfPrevious();
  const double factor = multiplier * ballast * ballast_lamp;
  std::vector<double> cd(n_v * n_h);
  for (size_t i = 0; i < cd.size(); ++i) {
    CELLAR_RETURN_IF_ERROR(tok.Number("every candela value", &cd[i]));
    if (!(cd[i] >= 0)) return tok.Error(tok.LineOfPrevious(), "negative candela value");
    cd[i] *= factor;
  }
  if (tok.next < tok.text.size()) {
    return tok.Error(tok.line[tok.next], "more numbers than the angle counts ask for ('" +
                                             tok.text[tok.next] + "')");
  }
  // Expand to the full circle, phi 0..360: plane k of `planes` at angle `angles[k]`, its values
  // those of file plane `source[k]`.
  std::vector<double> angles;
  std::vector<size_t> source;
  auto add = [&](double a, size_t s) {
    angles.push_back(a);
    source.push_back(s);
  };
  const double last = h.back();
  if (h.front() != 0) {
    return tok.Error(h_line, "horizontal angles from " + Num(h.front()) +
                                 " are not supported (type C tables must start at 0)");
  }
  if (n_h == 1) {
    add(0, 0), add(360, 0);
  } else if (last == 90 || last == 180) {
    // Mirror about the C0-C180 plane (and, for 90, about C90-C270 first).
    std::vector<double> half_a;
    std::vector<size_t> half_s;
    for (size_t i = 0; i < n_h; ++i) half_a.push_back(h[i]), half_s.push_back(i);
    if (last == 90) {
      for (size_t i = n_h - 1; i-- > 0;) half_a.push_back(180 - h[i]), half_s.push_back(i);
    }
    for (size_t i = 0; i < half_a.size(); ++i) add(half_a[i], half_s[i]);
    for (size_t i = half_a.size() - 1; i-- > 0;) add(360 - half_a[i], half_s[i]);
  } else if (last == 360) {
    for (size_t i = 0; i < n_h; ++i) add(h[i], i);
  } else if (last > 180) {
    for (size_t i = 0; i < n_h; ++i) add(h[i], i);
    add(360, 0);  // the table wraps to its 0 plane
  } else {
    return tok.Error(h_line, "horizontal angles ending at " + Num(last) +
                                 " are not a type C symmetry (0, 0-90, 0-180 or 0-360)");
  }
  std::vector<float> theta(v.begin(), v.end()), phi(angles.begin(), angles.end());
  std::vector<float> candela(n_v * angles.size());
  for (size_t k = 0; k < angles.size(); ++k) {
    for (size_t t = 0; t < n_v; ++t) candela[k * n_v + t] = float(cd[source[k] * n_v + t]);
  }
  Status s = IntensityTable::Make(std::move(theta), std::move(phi), std::move(candela), &out->table);
  if (!s.ok()) return Status::InvalidArgument(name + ":" + std::to_string(h_line) + ": " + s.message());
  return Status::OK();
}

Status ReadIesFile(const std::string& path, IesPhotometry* out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::IOError(path + ": cannot read the IES file (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) return Status::IOError(path + ": cannot read the IES file");
  return ParseIes(ss.str(), path, out);
}

}  // namespace cellar
