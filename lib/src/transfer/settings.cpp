#include "stylefill/transfer/settings.hpp"

namespace stylefill::transfer {

std::string to_string(Method m) {
  switch (m) {
    case Method::core: return "core";
    case Method::windowed: return "windowed";
    case Method::segmented: return "segmented";
    case Method::generalized: return "generalized";
  }
  return "?";
}

std::vector<double> paper_window_seconds() { return {17.0 / 120.0, 19.0 / 120.0, 21.0 / 120.0}; }

bool uses_windows(Method m) { return m == Method::windowed || m == Method::generalized; }

std::string to_string(DcPolicy p) {
  switch (p) {
    case DcPolicy::signed_mean: return "signed_mean";
    case DcPolicy::magnitude: return "magnitude";
    case DcPolicy::keep: return "keep";
  }
  return "?";
}

std::string to_string(PhaseTerm p) { return p == PhaseTerm::paper ? "paper" : "style_change"; }
std::string to_string(Pairing p) { return p == Pairing::nearest ? "nearest" : "dtw"; }
std::string to_string(SourceSelection s) {
  switch (s) {
    case SourceSelection::power: return "power";
    case SourceSelection::blend: return "blend";
  }
  return "?";
}

std::string to_string(AcPolicy p) {
  switch (p) {
    case AcPolicy::eq5: return "eq5";
    case AcPolicy::eq5_then_ratio: return "eq5_then_ratio";
    case AcPolicy::ratio: return "ratio";
  }
  return "?";
}

std::string to_string(WindowSelection w) { return w == WindowSelection::blend ? "blend" : "nearest"; }

Result<Method> parse_method(const std::string& s) {
  if (s == "core") return Method::core;
  if (s == "windowed") return Method::windowed;
  if (s == "segmented") return Method::segmented;
  if (s == "generalized") return Method::generalized;
  return make_error(ErrorCode::usage, "unknown method '" + s + "' (expected core, windowed, generalized or segmented)");
}

}  // namespace stylefill::transfer
