// The one --init grammar (levelset/init_spec.h) and the one number parser (core/parse_number.h).
#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"
#include "cutflow/levelset/init_spec.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace cutflow;

TEST_CASE("parse_double and parse_integer take whole tokens only, in any locale") {
  CHECK(parse_double("1.5") == 1.5);
  CHECK(parse_double("+2e-3") == 2e-3);
  CHECK(parse_double("-7") == -7.0);
  CHECK(std::isinf(*parse_double("inf")));  // callers decide about non-finite values
  for (const char* bad : {"", " 1", "1 ", "1.5x", "+", "+-1", "0x10", "1,5", "--1"}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_double(bad));
  }
  CHECK(parse_integer("42") == 42LL);
  CHECK(parse_integer("+3") == 3LL);
  for (const char* bad : {"", "4.0", "1e3", "99999999999999999999", "x"}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_integer(bad));
  }
  CHECK(split("a,,b", ',') == std::vector<std::string>{"a", "", "b"});
  CHECK(split("", ',') == std::vector<std::string>{""});
}

TEST_CASE("parse_init_spec reads every form and tells the flows apart") {
  using K = InitSpec::Kind;
  CHECK(parse_init_spec("").kind == K::Default);
  CHECK(parse_init_spec("plane-per-component").kind == K::PlanePerComponent);
  const InitSpec plane = parse_init_spec("plane:0,0,1,0.25");
  CHECK(plane.kind == K::Plane);
  CHECK(plane.numbers == std::vector<double>{0, 0, 1, 0.25});
  CHECK_FALSE(plane.multi_region());
  const InitSpec random = parse_init_spec("random:5,7");
  CHECK(random.kind == K::Random);
  CHECK(random.regions == 5);
  CHECK(random.seed == 7u);
  CHECK(parse_init_spec("normals:8").regions == 8);
  CHECK(parse_init_spec("meancurv:3").kind == K::MeanCurvature);
  const InitSpec patch = parse_init_spec("patch:0,0,1,0.5");
  CHECK(patch.kind == K::Patch);
  CHECK(patch.numbers[3] == 0.5);
  const InitSpec labels = parse_init_spec("labels:my:file.txt");  // the path may hold colons
  CHECK(labels.kind == K::Labels);
  CHECK(labels.file == "my:file.txt");
  CHECK(labels.name() == "labels file my:file.txt");
  for (const char* multi : {"normals:2", "meancurv:2", "random:2", "patch:0,0,0,1", "labels:x"})
    CHECK(parse_init_spec(multi).multi_region());
  for (const char* two : {"", "plane-per-component", "plane:1,0,0,0"})
    CHECK_FALSE(parse_init_spec(two).multi_region());
}

TEST_CASE("parse_init_spec refuses malformed specs with a message naming them") {
  auto message = [](const std::string& spec) {
    try {
      parse_init_spec(spec);
    } catch (const ArgumentError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  CHECK(message("voronoi:3").find("--init voronoi:3: unknown initialization (supported: plane:") ==
        0);
  CHECK(message("normals").find("unknown initialization") != std::string::npos);
  CHECK(message("plane:1,0,0") == "--init plane:1,0,0: expected plane:NX,NY,NZ,D");
  CHECK(message("plane:0,0,0,1") ==
        "--init plane:0,0,0,1: the normal must be a finite nonzero vector");
  CHECK(message("plane:1,0,nan,0") == "--init plane:1,0,nan,0: 'nan' is not a number");
  CHECK(message("normals:1") == "--init normals:1: the region count must be in [2, 256], got 1");
  CHECK(message("normals:2.5") == "--init normals:2.5: '2.5' is not an integer");
  CHECK(message("normals:3,4") == "--init normals:3,4: expected normals:K");
  CHECK(message("random:3,2,1") == "--init random:3,2,1: expected random:K[,SEED]");
  CHECK(message("random:3,-1") == "--init random:3,-1: the seed must be in [0, 2^32)");
  CHECK(message("patch:0,0,1,0") == "--init patch:0,0,1,0: the radius must be positive");
  CHECK(message("labels:").find("unknown initialization") != std::string::npos);
}
