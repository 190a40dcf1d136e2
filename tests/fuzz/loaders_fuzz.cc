// The loaders of what a user (or a stranger's file) hands the toolkit, one
// libFuzzer target each: FPR_FUZZ_LOADER picks which (tests/fuzz/
// CMakeLists.txt). Each takes the input as its file, through the same
// entry point the programs call. The rule under test (docs/formats.md):
// bad input is a ConfigError naming the file; anything else escaping
// (another exception, a crash, a sanitizer report, a hang) is a finding.
//
// The files that name others (a scenario's robot, a drone's camera) are
// written in a scratch copy of data/'s layout whose other folders link to
// the real data/, so "../robots/ls2n-fpr.yaml" resolves and the mutations
// reach past the first lookup.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "fpr/common/config.h"
#include "fuzz_support.h"

#if defined(FPR_FUZZ_ROBOT)
#include "fpr/model/robot_description.h"
#elif defined(FPR_FUZZ_CAMERA) || defined(FPR_FUZZ_VISP_XML)
#include "fpr/io/camera_io.h"
#elif defined(FPR_FUZZ_EXTRINSICS)
#include "fpr/io/extrinsics.h"
#elif defined(FPR_FUZZ_SCENARIO) || defined(FPR_FUZZ_FAULTS)
#include "fpr/sim/scenario.h"
#elif defined(FPR_FUZZ_DRONE_CONFIG)
#include "fpr/io/drone_config.h"
#elif defined(FPR_FUZZ_CSV)
#include "fpr/io/csv.h"
#elif defined(FPR_FUZZ_SEQUENCE)
#include "fpr/io/image_source.h"
#include "fpr/io/sequence.h"
#elif defined(FPR_FUZZ_IMAGE)
#include "fpr/io/image_source.h"
#else
#error "FPR_FUZZ_<LOADER> not defined"
#endif

namespace {

namespace fs = std::filesystem;

// <scratch>/data/<folder>/<name>, the other folders of data/ linked.
[[maybe_unused]] std::string WriteInDataLayout(const std::string& folder, const std::string& name,
                                               std::string_view bytes) {
  static const fs::path root = [] {
    const fs::path r = fpr::fuzz::ScratchDir() / "data";
    fs::create_directories(r);
    for (const auto& e : fs::directory_iterator(fs::path(FPR_SOURCE_DIR) / "data")) {
      if (e.is_directory()) fs::create_directory_symlink(e.path(), r / e.path().filename());
    }
    return r;
  }();
  fs::create_directories(root / ("fuzz-" + folder));  // beside the links: "../robots/x" resolves as in data/
  return fpr::fuzz::WriteScratch("data/fuzz-" + folder + "/" + name, bytes);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  try {
#if defined(FPR_FUZZ_ROBOT)
    (void)fpr::model::RobotDescriptionFromYaml(std::string(input), "fuzz.yaml");
#elif defined(FPR_FUZZ_CAMERA)
    (void)fpr::io::LoadCamera(fpr::fuzz::WriteScratch("camera.yaml", input));
#elif defined(FPR_FUZZ_VISP_XML)
    (void)fpr::io::LoadVispXml(fpr::fuzz::WriteScratch("camera.xml", input));
#elif defined(FPR_FUZZ_EXTRINSICS)
    (void)fpr::io::LoadExtrinsics(fpr::fuzz::WriteScratch("extrinsics.yaml", input));
#elif defined(FPR_FUZZ_SCENARIO)
    (void)fpr::sim::LoadScenario(WriteInDataLayout("scenarios", "fuzz.yaml", input));
#elif defined(FPR_FUZZ_FAULTS)
    fpr::sim::SimulationConfig sim;
    fpr::sim::LoadFaults(fpr::fuzz::WriteScratch("faults.yaml", input), 3, 30.0, sim);
#elif defined(FPR_FUZZ_DRONE_CONFIG)
    (void)fpr::io::LoadDroneConfig(WriteInDataLayout("drones", "fuzz.yaml", input));
#elif defined(FPR_FUZZ_CSV)
    // Every cell through the typed readers, as the dataset readers use them.
    const fpr::io::CsvTable t = fpr::io::CsvTable::Load(fpr::fuzz::WriteScratch("table.csv", input));
    for (std::size_t c = 0; c < t.Columns(); ++c) {
      fpr::fuzz::Require(t.Column(t.Header(c)) == c, "CSV: one column per name, none shadowed");
      for (std::size_t r = 0; r < t.Rows(); ++r) {
        try {
          (void)t.Double(r, c);
        } catch (const fpr::ConfigError&) {
        }
        try {
          (void)t.Int64(r, c);
        } catch (const fpr::ConfigError&) {
        }
      }
    }
#elif defined(FPR_FUZZ_SEQUENCE)
    // A whole dataset in one input (fuzz_support.h's "@@file NAME" parts),
    // opened and every frame read as fpr-replay does.
    const fs::path dir = fpr::fuzz::ScratchDir() / "sequence";
    fs::remove_all(dir);
    fs::create_directories(dir / "images");
    for (const fpr::fuzz::NamedPart& p : fpr::fuzz::SplitFiles(input)) {
      fpr::fuzz::WriteScratch("sequence/" + p.name, p.bytes);
    }
    const fpr::io::SequenceDataset d = fpr::io::SequenceDataset::Open(dir.string());
    auto source = fpr::io::OpenSequenceSource(d);
    fpr::io::StampedImage frame;
    for (int k = 0; k < 8 && source->Next(frame); ++k) {
      fpr::fuzz::Require(!frame.error.empty() || frame.gray.type() == CV_8UC1,
                         "sequence: a frame is grey or has an error");
    }
#elif defined(FPR_FUZZ_IMAGE)
    // The image-source decode path: the header's size checked first, then
    // OpenCV's decoders (built without our instrumentation: ASan still
    // sees their heap), then the conversion to grey.
    std::string error;
    const std::string path = fpr::fuzz::WriteScratch("image", input);  // OpenCV goes by content
    const auto declared = fpr::io::ImageHeaderSize(path);
    const cv::Mat gray = fpr::io::ReadGrayImage(path, error);
    if (!gray.empty()) {
      fpr::fuzz::Require(error.empty() && gray.type() == CV_8UC1, "image: grey, without an error");
      fpr::fuzz::Require(1LL * gray.rows * gray.cols <= fpr::io::kMaxImagePixels, "image: within the pixel limit");
      fpr::fuzz::Require(!declared || (declared->width == gray.cols && declared->height == gray.rows),
                         "image: the size its header declared (what was checked before decoding)");
    } else {
      fpr::fuzz::Require(!error.empty(), "image: none, and a reason");
    }
#endif
  } catch (const fpr::ConfigError&) {
    // The user's answer: fine.
  }
  return 0;
}
