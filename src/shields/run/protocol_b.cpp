#include "shields/run/protocol_b.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/run/rest_window.hpp"
#include "shields/run/run_outputs.hpp"

namespace shields {

OnsetSettings OnsetSettings::from(const ParamSet& params, const Model& model) {
  OnsetSettings s;
  s.a_thresh = model.a_thresh;
  // With a rest window (run/rest_window.hpp) a check window is at least its block, whose verdict
  // on the level just set it then reads at its end.
  s.window_steps = std::max<std::int64_t>(
      {1, std::llround(params.real("run.check_window") * model.collision_time / model.dt),
       RestWindow(model).steps()});
  s.sample_every =
      std::max<std::int64_t>(1, std::llround(params.real("run.hold_sample_interval") / model.dt));
  s.t_max = params.real("run.t_max");
  s.t_hold_max = params.real("run.t_hold_max");
  s.ramp_fraction = params.real("run.ramp_fraction");
  s.theta_max = params.real("run.theta_max");
  s.mobile_accel_ratio = params.real("run.mobile_accel_ratio");
  s.mobile_speed = params.real("run.mobile_speed");
  const std::string measure = params.string("run.mobile_measure");
  if (measure == "grain_flux") {
    s.mobile_speed = params.real("run.mobile_flux");
    s.mobile_scale = static_cast<double>(model.n) / model.width;  // lengths in D_s
  } else if (measure == "local_flux") {
    s.mobile_speed = params.real("run.mobile_flux");
    s.mobile_window = params.real("run.mobile_window");
  }
  s.mobilization_fraction = params.real("run.mobilization_fraction");
  return s;
}

double local_flux(const double* x, const double* vx, std::size_t n, double width, double window,
                  std::vector<double>& sum) {
  const auto count = static_cast<std::size_t>(std::max(1.0, std::floor(width / window)));
  const double w = width / static_cast<double>(count);
  sum.assign(count, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    sum[std::min(count - 1, static_cast<std::size_t>(std::max(0.0, x[i] / w)))] += vx[i];
  return *std::max_element(sum.begin(), sum.end()) / w;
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
  // First crossing of a_thresh since the bed was last at rest (docs/model.md, protocol B).
  if (!crossed_ && bed.a_max() > s_.a_thresh) {
    crossed_ = true;
    cross_time_ = bed.time();
    cross_depth_ = bed.failure_depth(s_.a_thresh);
  }
  if (mode_ == Mode::Ramp)
    ramp(bed);
  else
    hold(bed);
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
  speed_ = HoldSpeed{};
}

// One sample of v̄_g during the hold: its record (t_m is read from the records) and the sums of
// the two late-time means, over the second half of the horizon (from the event's start + t_max/2)
// and, with the early verdict, over the second half of its clock (mobile_since_ + t_hold_max/2).
void ProtocolB::sample(double t, double v) {
  if (speed_.record_t.empty() || v > speed_.record_v.back()) {
    speed_.record_t.push_back(t);
    speed_.record_v.push_back(v);
  }
  if (t >= event_.start + 0.5 * s_.t_max) speed_.horizon_sum += v, ++speed_.horizon_count;
  if (s_.t_hold_max > 0 && mobile_since_ >= 0 && t >= mobile_since_ + 0.5 * s_.t_hold_max)
    speed_.early_sum += v, ++speed_.early_count;
}

// Θ fixed until the bed is at rest again (temporary motion or a rearrangement) or the motion is
// permanent: still mobile when the horizon t_max since the event's start has passed, or, with the
// early verdict run.t_hold_max > 0, t_hold_max after it turned mobile.
void ProtocolB::hold(Bed& bed) {
  const double t = bed.time();
  // The measure: v̄_g, or with mobile_measure = local_flux the largest window's grain flux.
  const double v = s_.mobile_window > 0 ? bed.local_flux(s_.mobile_window) : bed.mean_vx();
  if ((bed.step() % s_.sample_every) == 0) sample(t, v);
  const bool mobile = bed.a_max() / s_.a_thresh > s_.mobile_accel_ratio &&
                      s_.mobile_scale * v > s_.mobile_speed;
  if (mobile && event_.first_mobile < 0) event_.first_mobile = t;
  if (mobile && mobile_since_ < 0) mobile_since_ = t;
  if (bed.at_rest()) {
    event_.end = t;
    event_.kind = event_.first_mobile >= 0 ? OnsetEvent::temporary : OnsetEvent::rearrangement;
    events_.push_back(event_);
    raise_theta(bed);
    mode_ = Mode::Ramp;
    return;
  }
  if (s_.t_hold_max > 0 && mobile_since_ >= 0 && t - mobile_since_ >= s_.t_hold_max - 1e-12) {
    // The early verdict: permanent only if the bed stayed mobile, its mean v̄_g over the second
    // half of the t_hold_max since it turned mobile above mobile_speed. A bed not at rest but
    // slower than that (settling with a few rattling grains, v̄_g ~ 0) goes on holding: at rest
    // it is temporary motion; mobile again, the clock starts anew.
    const double late = speed_.early_count ? speed_.early_sum / speed_.early_count : std::nan("");
    if (s_.mobile_scale * late > s_.mobile_speed) {
      fail(bed, late);
      return;
    }
    mobile_since_ = -1;
    speed_.early_sum = 0;
    speed_.early_count = 0;
  }
  if (t - event_.start >= s_.t_max - 1e-12) {
    // The horizon: the protocol-A clock of "never stopped" (docs/protocols.md). Mobile over its
    // second half, the motion is permanent; neither at rest nor mobile (a creeping bed), the run
    // ends undecided ("t_max"), the open hold no event.
    const double late =
        speed_.horizon_count ? speed_.horizon_sum / speed_.horizon_count : std::nan("");
    if (s_.mobile_scale * late > s_.mobile_speed) fail(bed, late);
    else end("t_max");
  }
}

void ProtocolB::fail(Bed& bed, double late_speed) {
  event_.end = bed.time();
  event_.kind = OnsetEvent::permanent;
  events_.push_back(event_);
  theta_failure_ = bed.theta();
  failure_depth_ = event_.failure_depth;
  mobilization_time_ = time_to_mobilize(late_speed);
  end("failed");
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

// From the event's start to the first sample of the hold at which v̄_g reaches
// mobilization_fraction (90 %) of its late-time mean: the first record at or above it.
double ProtocolB::time_to_mobilize(double late_speed) const {
  if (!std::isfinite(late_speed)) return std::nan("");
  const double target = s_.mobilization_fraction * late_speed;
  for (std::size_t k = 0; k < speed_.record_t.size(); ++k)
    if (speed_.record_v[k] >= target) return speed_.record_t[k] - event_.start;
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
  s.put("mobile_since", mobile_since_);
  s.put_vector("record_t", speed_.record_t);
  s.put_vector("record_v", speed_.record_v);
  s.put("horizon_sum", speed_.horizon_sum);
  s.put("horizon_count", speed_.horizon_count);
  s.put("early_sum", speed_.early_sum);
  s.put("early_count", speed_.early_count);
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
  // Checkpoints written before the clock was kept apart from first_mobile: the same thing.
  mobile_since_ = s.has("mobile_since") ? s.get<double>("mobile_since") : event_.first_mobile;
  speed_ = HoldSpeed{};
  if (s.has("record_t")) {
    speed_.record_t = s.get_vector<double>("record_t");
    speed_.record_v = s.get_vector<double>("record_v");
    speed_.horizon_sum = s.get<double>("horizon_sum");
    speed_.horizon_count = s.get<std::int64_t>("horizon_count");
    speed_.early_sum = s.get<double>("early_sum");
    speed_.early_count = s.get<std::int64_t>("early_count");
    if (speed_.record_t.size() != speed_.record_v.size())
      throw Error("checkpoint section 'protocol.B': record_t and record_v differ in length");
  } else {
    // A checkpoint that kept every sample of the hold: the same records and sums from them.
    const auto t = s.get_vector<double>("sample_t");
    const auto v = s.get_vector<double>("sample_v");
    if (t.size() != v.size())
      throw Error("checkpoint section 'protocol.B': sample_t and sample_v differ in length");
    for (std::size_t k = 0; k < t.size(); ++k) sample(t[k], v[k]);
  }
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
  r["early_verdict"] = number_or_null(s_.t_hold_max > 0 ? s_.t_hold_max : NAN);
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
