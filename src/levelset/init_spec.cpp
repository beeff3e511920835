#include "cutflow/levelset/init_spec.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"

#include <cmath>

namespace cutflow {

namespace {

const char* const kForms =
    "plane:NX,NY,NZ,D, plane-per-component, normals:K, random:K[,SEED], meancurv:K, "
    "patch:X,Y,Z,R, labels:FILE";

[[noreturn]] void fail(const InitSpec& s, const std::string& why) {
  throw ArgumentError(s.name() + ": " + why);
}

double number(const InitSpec& s, const std::string& item) {
  const auto x = parse_double(item);
  if (!x || !std::isfinite(*x)) fail(s, "'" + item + "' is not a number");
  return *x;
}

long long integer(const InitSpec& s, const std::string& item) {
  const auto x = parse_integer(item);
  if (!x) fail(s, "'" + item + "' is not an integer");
  return *x;
}

}  // namespace

bool InitSpec::multi_region() const {
  return kind == Kind::Normals || kind == Kind::MeanCurvature || kind == Kind::Random ||
         kind == Kind::Patch || kind == Kind::Labels;
}

std::string InitSpec::name() const {
  return kind == Kind::Labels ? "labels file " + file : "--init " + text;
}

InitSpec parse_init_spec(const std::string& text) {
  InitSpec s;
  s.text = text;
  if (text.empty()) return s;
  if (text == "plane-per-component") {
    s.kind = InitSpec::Kind::PlanePerComponent;
    return s;
  }
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const std::string body = colon == std::string::npos ? "" : text.substr(colon + 1);
  if (colon == std::string::npos || body.empty())
    fail(s, "unknown initialization (supported: " + std::string(kForms) + ")");
  if (kind == "labels") {
    s.kind = InitSpec::Kind::Labels;
    s.file = body;
    return s;
  }
  const std::vector<std::string> args = split(body, ',');
  if (kind == "plane" || kind == "patch") {
    const bool plane = kind == "plane";
    s.kind = plane ? InitSpec::Kind::Plane : InitSpec::Kind::Patch;
    for (const auto& a : args) s.numbers.push_back(number(s, a));
    if (s.numbers.size() != 4)
      fail(s, plane ? "expected plane:NX,NY,NZ,D" : "expected patch:X,Y,Z,R");
    if (plane && s.numbers[0] == 0 && s.numbers[1] == 0 && s.numbers[2] == 0)
      fail(s, "the normal must be a finite nonzero vector");
    if (!plane && !(s.numbers[3] > 0)) fail(s, "the radius must be positive");
    return s;
  }
  if (kind == "normals" || kind == "meancurv" || kind == "random") {
    s.kind = kind == "normals"    ? InitSpec::Kind::Normals
             : kind == "meancurv" ? InitSpec::Kind::MeanCurvature
                                  : InitSpec::Kind::Random;
    const size_t most = s.kind == InitSpec::Kind::Random ? 2 : 1;
    if (args.size() > most)
      fail(s, most == 2 ? "expected random:K[,SEED]" : "expected " + kind + ":K");
    const long long k = integer(s, args[0]);
    if (k < 2 || k > 256) fail(s, "the region count must be in [2, 256], got " + args[0]);
    s.regions = static_cast<int>(k);
    if (args.size() == 2) {
      const long long seed = integer(s, args[1]);
      if (seed < 0 || seed > 0xffffffffLL) fail(s, "the seed must be in [0, 2^32)");
      s.seed = static_cast<unsigned>(seed);
    }
    return s;
  }
  fail(s, "unknown initialization (supported: " + std::string(kForms) + ")");
}

}  // namespace cutflow
