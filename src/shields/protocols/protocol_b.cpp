#include "shields/protocols/protocol_b.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "shields/model/error.hpp"
#include "shields/protocols/run_outputs.hpp"

namespace shields {

OnsetSettings OnsetSettings::from(const ParamSet& params, const Model& model) {
  OnsetSettings s;
  s.a_thresh = model.a_thresh;
  s.window_steps = std::max<std::int64_t>(
      1, std::llround(params.real("run.check_window") * model.collision_time / model.dt));
  s.sample_every =
      std::max<std::int64_t>(1, std::llround(params.real("run.hold_sample_interval") / model.dt));
  s.t_max = params.real("run.t_max");
  s.t_hold_max = params.real("run.t_hold_max");
  s.ramp_fraction = params.real("run.ramp_fraction");
  s.theta_max = params.real("run.theta_max");
  s.mobile_accel_ratio = params.real("run.mobile_accel_ratio");
  s.mobile_speed = params.real("run.mobile_speed");
  if (params.string("run.mobile_measure") == "grain_flux") {
    s.mobile_speed = params.real("run.mobile_flux");
    s.mobile_scale = static_cast<double>(model.n) / model.width;  // lengths in D_s
  }
  s.mobilization_fraction = params.real("run.mobilization_fraction");
  return s;
}

const char* event_kind_name(std::int32_t kind) {
  switch (kind) {
    case OnsetEvent::rearrangement: return "rearrangement";
    case OnsetEvent::temporary: return "temporary";
    case OnsetEvent::permanent: return "permanent";
  }
  return "open";
}

void ProtocolB::start(Bed& bed) { window_end_ = bed.step() + s_.window_steps; }

void ProtocolB::update(Bed& bed) {
  // First crossing of a_thresh since the bed was last at rest (MODEL.md §7.4).
  if (!crossed_ && bed.a_max() > s_.a_thresh) {
    crossed_ = true;
    cross_time_ = bed.time();
    cross_depth_ = bed.failure_depth(s_.a_thresh);
  }
  if (mode_ == Mode::Ramp)
    ramp(bed);
  else
    hold(bed);
  if (!ended() && past(bed, s_.t_max)) end("t_max");
}

// At the end of each window: a bed at rest gets the next Θ; otherwise Θ is held.
void ProtocolB::ramp(Bed& bed) {
  if (bed.step() < window_end_) return;
  if (bed.at_rest()) {
    raise_theta(bed);
    return;
  }
  mode_ = Mode::Hold;
  event_ = OnsetEvent{};
  event_.theta = bed.theta();
  event_.start = crossed_ ? cross_time_ : bed.time();
  event_.failure_depth = crossed_ ? cross_depth_ : std::nan("");
  event_.kind = OnsetEvent::open;
  mobile_since_ = -1;
  sample_t_.clear();
  sample_v_.clear();
}

// Θ fixed until the bed is at rest again or the motion is permanent.
void ProtocolB::hold(Bed& bed) {
  const double t = bed.time();
  if ((bed.step() % s_.sample_every) == 0) {
    sample_t_.push_back(t);
    sample_v_.push_back(bed.mean_vx());
  }
  const bool mobile = bed.a_max() / s_.a_thresh > s_.mobile_accel_ratio &&
                      s_.mobile_scale * bed.mean_vx() > s_.mobile_speed;
  if (mobile && event_.first_mobile < 0) event_.first_mobile = t;
  if (mobile && mobile_since_ < 0) mobile_since_ = t;
  if (bed.at_rest()) {
    event_.end = t;
    event_.kind = event_.first_mobile >= 0 ? OnsetEvent::temporary : OnsetEvent::rearrangement;
    events_.push_back(event_);
    raise_theta(bed);
    mode_ = Mode::Ramp;
  } else if (mobile_since_ >= 0 && t - mobile_since_ >= s_.t_hold_max - 1e-12) {
    // Permanent only if the bed stayed mobile: its mean v̄_g over the second half of the
    // t_hold_max since it turned mobile exceeds mobile_speed. A bed that is not at rest but
    // slower than that (settling with a few rattling grains, v̄_g ~ 0) goes on holding: at rest
    // it is temporary motion; mobile again, the clock starts anew.
    if (!(s_.mobile_scale * late_mean_speed() > s_.mobile_speed)) {
      mobile_since_ = -1;
      return;
    }
    event_.end = t;
    event_.kind = OnsetEvent::permanent;
    events_.push_back(event_);
    theta_failure_ = bed.theta();
    failure_depth_ = event_.failure_depth;
    mobilization_time_ = time_to_mobilize();
    end("failed");
  }
}

void ProtocolB::raise_theta(Bed& bed) {
  const double next = bed.theta() * (1.0 + s_.ramp_fraction);
  crossed_ = false;
  window_end_ = bed.step() + s_.window_steps;
  if (next >= s_.theta_max) {
    end("theta_max");
    return;
  }
  bed.set_theta(next);
}

// The mean of the v̄_g samples over the second half of the current t_hold_max clock (from
// mobile_since_ + t_hold_max / 2); NaN without samples there.
double ProtocolB::late_mean_speed() const {
  const double late_from = mobile_since_ + 0.5 * s_.t_hold_max;
  double sum = 0;
  int count = 0;
  for (std::size_t k = 0; k < sample_t_.size(); ++k)
    if (sample_t_[k] >= late_from) sum += sample_v_[k], ++count;
  return count ? sum / count : std::nan("");
}

// From the first crossing to the first time v̄_g reaches mobilization_fraction (90 %) of its
// late-time mean (late_mean_speed of the clock that ended the hold as permanent).
double ProtocolB::time_to_mobilize() const {
  const double late = late_mean_speed();
  if (!std::isfinite(late)) return std::nan("");
  const double target = s_.mobilization_fraction * late;
  for (std::size_t k = 0; k < sample_t_.size(); ++k)
    if (sample_v_[k] >= target) return sample_t_[k] - event_.start;
  return std::nan("");
}

namespace {

// Events as one vector per field, keys "<prefix>.<field>".
void put_events(io::CheckpointSection& s, const std::string& prefix,
                const std::vector<OnsetEvent>& events) {
  std::vector<double> theta, start, end, depth, first;
  std::vector<std::int32_t> kind;
  for (const auto& e : events) {
    theta.push_back(e.theta);
    start.push_back(e.start);
    end.push_back(e.end);
    depth.push_back(e.failure_depth);
    first.push_back(e.first_mobile);
    kind.push_back(e.kind);
  }
  s.put_vector(prefix + ".theta", theta);
  s.put_vector(prefix + ".start", start);
  s.put_vector(prefix + ".end", end);
  s.put_vector(prefix + ".failure_depth", depth);
  s.put_vector(prefix + ".first_mobile", first);
  s.put_vector(prefix + ".kind", kind);
}

std::vector<OnsetEvent> get_events(const io::CheckpointSection& s, const std::string& prefix) {
  const auto theta = s.get_vector<double>(prefix + ".theta");
  const auto start = s.get_vector<double>(prefix + ".start");
  const auto end = s.get_vector<double>(prefix + ".end");
  const auto depth = s.get_vector<double>(prefix + ".failure_depth");
  const auto first = s.get_vector<double>(prefix + ".first_mobile");
  const auto kind = s.get_vector<std::int32_t>(prefix + ".kind");
  const std::size_t n = theta.size();
  if (start.size() != n || end.size() != n || depth.size() != n || first.size() != n ||
      kind.size() != n)
    throw Error("checkpoint section 'protocol.B': the fields of '" + prefix + "' differ in length");
  std::vector<OnsetEvent> events(n);
  for (std::size_t k = 0; k < n; ++k)
    events[k] = OnsetEvent{theta[k], start[k], end[k], depth[k], first[k], kind[k]};
  return events;
}

}  // namespace

void ProtocolB::save(io::CheckpointSection& s) const {
  s.put("mode", static_cast<std::int32_t>(mode_));
  s.put("window_end", window_end_);
  s.put<std::int32_t>("crossed", crossed_ ? 1 : 0);
  s.put("cross_time", cross_time_);
  s.put("cross_depth", cross_depth_);
  put_events(s, "events", events_);
  put_events(s, "open_event", {event_});
  s.put_vector("sample_t", sample_t_);
  s.put_vector("sample_v", sample_v_);
  s.put("mobile_since", mobile_since_);
}

void ProtocolB::load(const io::CheckpointSection& s) {
  const auto mode = s.get<std::int32_t>("mode");
  if (mode != 0 && mode != 1) throw Error(fmt::format("checkpoint: protocol-B mode {} is unknown", mode));
  mode_ = static_cast<Mode>(mode);
  window_end_ = s.get<std::int64_t>("window_end");
  crossed_ = s.get<std::int32_t>("crossed") != 0;
  cross_time_ = s.get<double>("cross_time");
  cross_depth_ = s.get<double>("cross_depth");
  events_ = get_events(s, "events");
  const auto open = get_events(s, "open_event");
  if (open.size() != 1) throw Error("checkpoint section 'protocol.B': no open event");
  event_ = open[0];
  sample_t_ = s.get_vector<double>("sample_t");
  sample_v_ = s.get_vector<double>("sample_v");
  // Checkpoints written before the clock was kept apart from first_mobile: the same thing.
  mobile_since_ = s.has("mobile_since") ? s.get<double>("mobile_since") : event_.first_mobile;
  if (sample_t_.size() != sample_v_.size())
    throw Error("checkpoint section 'protocol.B': sample_t and sample_v differ in length");
}

namespace {
nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
}  // namespace

void ProtocolB::results(nlohmann::json& r) const {
  r["theta_failure"] = number_or_null(theta_failure_);
  r["failure_depth"] = number_or_null(failure_depth_);
  r["mobilization_time"] = number_or_null(mobilization_time_);
  nlohmann::json ev = nlohmann::json::array();
  for (const auto& e : events_)
    ev.push_back({{"theta", e.theta},
                  {"start", e.start},
                  {"end", e.end},
                  {"kind", event_kind_name(e.kind)},
                  {"first_mobile", number_or_null(e.first_mobile >= 0 ? e.first_mobile : NAN)},
                  {"failure_depth", number_or_null(e.failure_depth)}});
  r["events"] = ev;
}

std::string ProtocolB::events_csv() const {
  std::string out = "index,theta,start,end,kind,first_mobile,failure_depth\n";
  for (std::size_t k = 0; k < events_.size(); ++k) {
    const auto& e = events_[k];
    out += fmt::format("{},{:.17g},{:.17g},{:.17g},{},{},{}\n", k, e.theta, e.start, e.end,
                       event_kind_name(e.kind),
                       e.first_mobile >= 0 ? fmt::format("{:.17g}", e.first_mobile) : "",
                       std::isfinite(e.failure_depth) ? fmt::format("{:.17g}", e.failure_depth)
                                                      : "");
  }
  return out;
}

void ProtocolB::write_files(const std::filesystem::path& dir) const {
  write_file_durably(dir / "events.csv", events_csv());
}

std::unique_ptr<Protocol> make_protocol_b(const ParamSet& params, const Model& model) {
  return std::make_unique<ProtocolB>(OnsetSettings::from(params, model));
}

}  // namespace shields
