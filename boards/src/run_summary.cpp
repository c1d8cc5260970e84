// The run summary as JSON (for scripts and CI) and as text (for people).

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "touchline/boards/robot.hpp"

namespace touchline::boards {

namespace {

nlohmann::ordered_json localization_json(const LocalizationReport& l) {
  using json = nlohmann::ordered_json;
  json out = {{"method", l.method},
              {"samples", l.samples},
              {"position_rmse_m", l.position_rmse_m},
              {"position_error_max_m", l.position_error_max_m},
              {"heading_rmse_deg", l.heading_rmse_deg},
              {"within_10cm", l.within_10cm},
              {"within_30cm", l.within_30cm},
              {"nees_mean", l.nees_mean},
              {"nees_within_95", l.nees_within_95},
              {"final_sigma_x_m", l.final_sigma_x_m},
              {"final_sigma_y_m", l.final_sigma_y_m}};
  json methods = json::object();
  for (const auto& m : l.methods) {
    methods[m.name] = {{"samples", m.samples},
                       {"position_rmse_m", m.position_rmse_m},
                       {"position_error_max_m", m.position_error_max_m},
                       {"heading_rmse_deg", m.heading_rmse_deg},
                       {"within_10cm", m.within_10cm},
                       {"within_30cm", m.within_30cm},
                       {"nees_samples", m.nees_samples},
                       {"nees_mean", m.nees_mean},
                       {"nees_within_95", m.nees_within_95},
                       {"fixes", m.fixes}};
    if (m.offered > 0) methods[m.name]["offered"] = m.offered;
    json paper = json::object();
    if (m.correct_block_rate) paper["correct_block_rate"] = *m.correct_block_rate;
    if (m.centred_block_rate) paper["centred_block_rate"] = *m.centred_block_rate;
    if (const auto& a = m.at_stops) {
      paper["stops"] = a->stops;
      paper["mean_abs_dx_m"] = a->mean_abs_dx_m;
      paper["mean_abs_dy_m"] = a->mean_abs_dy_m;
      paper["mean_abs_dheading_deg"] = a->mean_abs_dheading_deg;
      paper["mean_position_error_m"] = a->mean_position_error_m;
    }
    if (m.ellipse_coverage) paper["ellipse_coverage"] = *m.ellipse_coverage;
    if (m.static_fixes) paper["static_fixes"] = *m.static_fixes;
    if (!paper.empty()) methods[m.name]["paper"] = paper;
    if (const auto& c = m.corner_matching) {
      methods[m.name]["corners"] = {{"frames", c->frames},       {"seen", c->seen},
                                    {"matched", c->matched},     {"ambiguous", c->ambiguous},
                                    {"unmatched", c->unmatched}, {"frames_with_pair", c->frames_with_pair}};
    }
  }
  out["methods"] = methods;
  if (l.fused.enabled) {
    const auto& f = l.fused;
    out["fused"] = {{"odometry_steps", f.odometry_steps},
                    {"odometry_steps_lost", f.odometry_steps_lost},
                    {"frames", f.frames},
                    {"frames_missed", f.frames_missed},
                    {"compass", {{"offered", f.compass_offered}, {"accepted", f.compass_accepted}}},
                    {"goal_corners", {{"offered", f.goal_corners_offered}, {"accepted", f.goal_corners_accepted}}},
                    {"poles", {{"offered", f.poles_offered}, {"accepted", f.poles_accepted}}},
                    {"fixes", {{"offered", f.fixes_offered}, {"accepted", f.fixes_accepted}}},
                    {"candidates", {{"offered", f.candidates_offered}, {"accepted", f.candidates_accepted}}},
                    {"gated", f.gated},
                    {"late", f.late},
                    {"too_old", f.too_old},
                    {"widened", f.widened},
                    {"stalls_discounted", f.stalls_discounted},
                    {"travel_discounted_m", f.travel_discounted_m},
                    {"health", f.health},
                    {"health_message", f.health_message}};
    if (f.multi_hypothesis) {
      out["fused"]["hypotheses"] = {{"count", f.hypotheses},
                                    {"spawned", f.spawned},
                                    {"merged", f.merged},
                                    {"pruned", f.pruned},
                                    {"validity", f.validity},
                                    {"goal_pair_fixes",
                                     {{"offered", f.goal_pair_fixes_offered}, {"accepted", f.goal_pair_fixes_accepted}}}};
    }
  }
  return out;
}

nlohmann::ordered_json vision_json(const VisionReport& v) {
  using json = nlohmann::ordered_json;
  if (!v.enabled) return nullptr;
  json out = {{"frames", v.frames},
              {"processed", v.processed},
              {"wrong_format", v.wrong_format},
              {"no_head_angles", v.no_head_angles},
              {"ball_seen", v.ball_seen},
              {"goals_seen", v.goals_seen},
              {"corners_occluded", v.corners_occluded},
              {"poles_seen", v.poles_seen},
              {"poles_complete", v.poles_complete},
              {"beacons_seen", v.beacons_seen}};
  if (v.scored) {
    out["truth"] = {{"ball_in_view", v.ball_in_view},
                    {"ball_found_in_view", v.ball_found_in_view},
                    {"ball_seen_out_of_view", v.ball_seen_out_of_view},
                    {"ball_blurred", v.ball_blurred},
                    {"ball_bearing_rmse_deg", v.ball_bearing_rmse_deg},
                    {"ball_distance_rel_rmse", v.ball_distance_rel_rmse},
                    {"head_angle_rmse_deg", v.head_angle_rmse_deg}};
  }
  return out;
}

nlohmann::ordered_json omni_vision_json(const OmniVisionReport& v) {
  using json = nlohmann::ordered_json;
  if (!v.enabled) return nullptr;
  json out = {{"frames", v.frames}, {"processed", v.processed}, {"corners", v.corners}};
  if (v.scored) {
    out["truth"] = {{"field_corners_in_view", v.field_corners_in_view},
                    {"field_corners_found", v.field_corners_found},
                    {"corner_pixel_rmse_px", v.corner_pixel_rmse_px},
                    {"corner_floor_rmse_m", v.corner_floor_rmse_m}};
  }
  return out;
}

nlohmann::ordered_json front_codes_json(const CodeReport& c) {
  using json = nlohmann::ordered_json;
  if (!c.enabled) return nullptr;
  json rejected = json::object();
  for (const auto& [reason, n] : c.rejected) rejected[reason] = n;
  return {{"frames", c.frames},         {"decoded", c.decoded},     {"accepted", c.accepted},
          {"rejected", rejected},       {"not_on_map", c.not_on_map}};
}

nlohmann::ordered_json route_json(const RouteReport& r) {
  using json = nlohmann::ordered_json;
  if (!r.enabled) return nullptr;
  json stops = json::array();
  for (const auto& st : r.stops) {
    stops.push_back({{"waypoint", st.waypoint},
                     {"x_m", st.x_m},
                     {"y_m", st.y_m},
                     {"heading_deg", st.heading_deg ? json(*st.heading_deg) : json(nullptr)},
                     {"stop_s", st.stop_s},
                     {"visits", st.visits},
                     {"truth_error_m", st.truth_error_m},
                     {"abs_dx_m", st.abs_dx_m},
                     {"abs_dy_m", st.abs_dy_m},
                     {"abs_dheading_deg", st.abs_dheading_deg},
                     {"position_error_m", st.position_error_m}});
    if (!st.methods.empty()) {
      json methods = json::object();
      for (const auto& m : st.methods) {
        methods[m.name] = {{"visits", m.visits},
                           {"abs_dx_m", m.abs_dx_m},
                           {"abs_dy_m", m.abs_dy_m},
                           {"position_error_m", m.position_error_m}};
      }
      stops.back()["methods"] = methods;
    }
  }
  return {{"source", r.source},
          {"waypoints", r.waypoints},
          {"stop_waypoints", r.stop_waypoints},
          {"loop", r.loop},
          {"finished", r.finished},
          {"stops_made", r.stops_made},
          {"stops_measured", r.stops_measured},
          {"landmark_turns", r.landmark_turns},
          {"stop_position_error_mean_m", r.stop_position_error_mean_m},
          {"stop_position_error_max_m", r.stop_position_error_max_m},
          {"stop_heading_error_max_deg", r.stop_heading_error_max_deg},
          {"stops", stops}};
}

}  // namespace

std::string summary_json(const RunSummary& s) {
  using json = nlohmann::ordered_json;
  json tasks = json::object();
  for (const auto& t : s.tasks) {
    tasks[t.name] = {{"period_us", t.period_us},
                     {"rate_hz", t.rate_hz},
                     {"divisor", t.divisor},
                     {"offset", t.offset},
                     {"thread", t.thread},
                     {"overrun_policy", t.overrun_policy},
                     {"budget_us", t.budget_us},
                     {"releases", t.releases},
                     {"overruns", t.overruns},
                     {"skipped_releases", t.skipped_releases},
                     {"over_budget", t.over_budget},
                     {"exec_us_mean", t.exec_us_mean},
                     {"exec_us_max", t.exec_us_max},
                     {"start_latency_us", {{"p99", t.start_latency_p99_us}, {"max", t.start_latency_max_us}}},
                     {"exec_histogram", {{"upper_us", t.exec_histogram_upper_us}, {"counts", t.exec_histogram}}}};
  }
  json devices = json::object();
  for (const auto& d : s.devices) {
    devices[d.role] = {{"backend", d.backend},       {"kind", d.kind},     {"health", d.health},
                       {"errors", d.errors},         {"timeouts", d.timeouts}, {"operations", d.operations},
                       {"last_error", d.last_error}};
  }
  json health_events = json::array();
  for (const auto& e : s.health_events) {
    health_events.push_back({{"t_s", e.t_s}, {"device", e.role}, {"from", e.from}, {"to", e.to}, {"message", e.message}});
  }
  json strategy = nullptr;
  if (s.strategy.enabled) {
    const auto& g = s.strategy;
    json states = json::object();
    for (const auto& st : g.states) states[st.name] = {{"entered", st.entered}, {"seconds", st.seconds}};
    strategy = {{"kind", g.kind},
                {"attack_goal", g.attack_goal},
                {"planner", g.planner},
                {"goals", g.goals},
                {"own_goals", g.own_goals},
                {"seconds_per_goal", g.goals > 0 ? json(g.seconds_per_goal) : json(nullptr)},
                {"goal_times_s", g.goal_times_s},
                {"balls_taken", g.balls_taken},
                {"balls_lost", g.balls_lost},
                {"goals_believed", g.goals_believed},
                {"obstacle_stops", g.obstacle_stops},
                {"timeouts", g.timeouts},
                {"stalls", g.stalls},
                {"stalls_held", g.stalls_held},
                {"no_progress", g.no_progress},
                {"final_state", g.final_state},
                {"states", states}};
  }
  json out = {
      {"touchline_version", s.touchline_version},
      {"board", s.board},
      {"seed", s.seed},
      {"time_mode", s.time_mode},
      {"duration_s", s.duration_s},
      {"executive",
       {{"base_period_us", s.base_period_us},
        {"ticks", s.ticks},
        {"overruns", s.overruns},
        {"slips", s.slips},
        {"wakeup_latency_us",
         {{"samples", s.wakeup_latency.samples},
          {"p50", s.wakeup_latency.p50_us},
          {"p99", s.wakeup_latency.p99_us},
          {"max", s.wakeup_latency.max_us},
          {"mean", s.wakeup_latency.mean_us}}},
        {"hyperperiod_ticks", s.hyperperiod_ticks},
        {"utilization", s.utilization},
        {"budget_utilization", s.budget_utilization},
        {"stopped_by_overrun", s.stopped_by_overrun},
        {"stopped_task", s.stopped_task},
        {"stopped_at_tick", s.stopped_at_tick},
        {"stopped_on_request", s.stopped_on_request},
        {"stop_signal", signal_name(s.stop_signal)},
        {"stop_latency_ms", s.stop_latency_ms},
        {"realtime_warnings", s.realtime_warnings},
        {"tasks", tasks}}},
      {"localization", localization_json(s.localization)},
      {"devices", devices},
      {"health_events", health_events},
      {"health_events_dropped", s.health_events_dropped},
      {"vision", vision_json(s.vision)},
      {"omni_vision", omni_vision_json(s.omni_vision)},
      {"front_codes", front_codes_json(s.front_codes)},
      {"strategy", strategy},
      {"match",
       {{"distance_driven_m", s.distance_driven_m},
        {"laps", s.laps},
        {"route", route_json(s.route)},
        {"wall_contacts", s.wall_contacts},
        {"robot_contact_s", s.robot_contact_s},
        {"world_history_misses", s.world_history_misses},
        {"ball_held_s", s.ball_held_s},
        {"reverse_collision_s", s.reverse_collision_s},
        {"lift_off_s", s.lift_off_s}}},
      {"wall_time_s", s.wall_time_s},
      {"trace_hash", s.trace_hash},
  };
  // The Ball Blaster's measures at the top level, as scripts compare boards by them.
  if (s.strategy.enabled) {
    out["goals"] = s.strategy.goals;
    out["seconds_per_goal"] = strategy["seconds_per_goal"];
  }
  if (s.recording.enabled) {
    const auto& r = s.recording;
    out["recording"] = {{"file", r.file},
                        {"records", r.records},
                        {"stored_bytes", r.stored_bytes},
                        {"frames", r.frames},
                        {"frame_raw_bytes", r.frame_raw_bytes},
                        {"frame_stored_bytes", r.frame_stored_bytes},
                        {"dropped", r.dropped},
                        {"waits", r.waits}};
  }
  if (s.replay.enabled) {
    const auto& r = s.replay;
    out["replay"] = {{"log", r.log},
                     {"log_complete", r.log_complete},
                     {"recorded_trace_hash", r.recorded_trace_hash},
                     {"trace_hash_matches", r.trace_hash_matches},
                     {"divergence", r.divergence.empty() ? json(nullptr) : json(r.divergence)}};
  }
  return out.dump(2) + "\n";
}

std::string signal_name(int signal) {
  if (signal == 0) return {};
  const char* abbrev = sigabbrev_np(signal);
  return abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(signal);
}

std::string summary_text(const RunSummary& s) {
  std::ostringstream out;
  out << std::fixed;
  out << "touchline " << s.touchline_version << ": " << s.board << ", seed " << s.seed << ", " << s.time_mode
      << " time, " << std::setprecision(1) << s.duration_s << " s of match in " << std::setprecision(2)
      << s.wall_time_s << " s\n\n";
  out << "executive  " << s.ticks << " ticks of " << s.base_period_us << " us, " << s.overruns << " overruns, "
      << s.slips << " slips, hyperperiod " << s.hyperperiod_ticks << " ticks, CPU busy "
      << std::setprecision(2) << s.utilization * 100.0 << "% of the time\n";
  if (s.wakeup_latency.samples > 0) {
    out << "  wake-up latency  p50 " << std::setprecision(1) << s.wakeup_latency.p50_us << " us, p99 "
        << s.wakeup_latency.p99_us << " us, max " << s.wakeup_latency.max_us << " us over "
        << s.wakeup_latency.samples << " ticks\n";
  }
  for (const auto& w : s.realtime_warnings) out << "  warning: " << w << "\n";
  if (s.stopped_by_overrun) {
    out << "  STOPPED: task '" << s.stopped_task << "' overran its deadline at tick " << s.stopped_at_tick
        << " and its policy is stop\n";
  }
  if (s.stopped_on_request) {
    out << "  STOPPED: " << (s.stop_signal != 0 ? signal_name(s.stop_signal) : std::string("a stop request"))
        << " before tick " << s.stopped_at_tick << ": wheels to zero, head held, " << std::setprecision(1)
        << s.stop_latency_ms << " ms after it came\n";
  }
  out << "  task           rate    thread  releases  overruns   skipped   mean us    max us\n";
  for (const auto& t : s.tasks) {
    char line[200];
    std::snprintf(line, sizeof line, "  %-12s %6.2f Hz %-5s %9llu %9llu %9llu %9.1f %9.1f\n", t.name.c_str(),
                  t.rate_hz, t.thread.c_str(), static_cast<unsigned long long>(t.releases),
                  static_cast<unsigned long long>(t.overruns), static_cast<unsigned long long>(t.skipped_releases),
                  t.exec_us_mean, t.exec_us_max);
    out << line;
  }
  out << "\nlocalization  method " << s.localization.method << ": position RMSE " << std::setprecision(3)
      << s.localization.position_rmse_m << " m (max " << s.localization.position_error_max_m << " m), heading RMSE "
      << std::setprecision(2) << s.localization.heading_rmse_deg << " deg, over " << s.localization.samples
      << " estimates; own sigma at the end " << std::setprecision(3) << s.localization.final_sigma_x_m << " m x "
      << s.localization.final_sigma_y_m << " m\n";
  for (const auto& m : s.localization.methods) {
    char line[240];
    std::snprintf(line, sizeof line,
                  "  %-11s RMSE %6.3f m, max %6.3f m, heading %5.2f deg, within 10 cm %5.1f%%, 30 cm %5.1f%%", m.name.c_str(),
                  m.position_rmse_m, m.position_error_max_m, m.heading_rmse_deg, 100.0 * m.within_10cm,
                  100.0 * m.within_30cm);
    out << line;
    if (m.nees_samples > 0) {
      std::snprintf(line, sizeof line, ", NEES mean %.2f (%.1f%% inside 95%%)", m.nees_mean, 100.0 * m.nees_within_95);
      out << line;
    }
    if (m.offered > 0) out << "; " << m.fixes << " of " << m.offered << " measurements accepted";
    if (m.correct_block_rate) {
      std::snprintf(line, sizeof line, ", in the true grid block %.1f%% (within half a block %.1f%%)",
                    100.0 * *m.correct_block_rate, 100.0 * m.centred_block_rate.value_or(0.0));
      out << line;
    }
    if (m.ellipse_coverage) {
      std::snprintf(line, sizeof line, ", the truth inside its ellipse %.1f%%", 100.0 * *m.ellipse_coverage);
      out << line;
    }
    out << "\n";
    if (const auto& a = m.at_stops) {
      std::snprintf(line, sizeof line,
                    "  %-11s at %llu stops: |dx| %.3f m, |dy| %.3f m, |dheading| %.2f deg, position error %.3f m\n", "",
                    static_cast<unsigned long long>(a->stops), a->mean_abs_dx_m, a->mean_abs_dy_m,
                    a->mean_abs_dheading_deg, a->mean_position_error_m);
      out << line;
    }
    if (const auto& c = m.corner_matching) {
      std::snprintf(line, sizeof line,
                    "  %-11s %llu frames: %llu L corners seen, %llu named, %llu ambiguous, %llu unmatched; %llu frames "
                    "with a pair%s\n",
                    "", static_cast<unsigned long long>(c->frames), static_cast<unsigned long long>(c->seen),
                    static_cast<unsigned long long>(c->matched), static_cast<unsigned long long>(c->ambiguous),
                    static_cast<unsigned long long>(c->unmatched), static_cast<unsigned long long>(c->frames_with_pair),
                    m.static_fixes ? (", " + std::to_string(*m.static_fixes) + " static fixes").c_str() : "");
      out << line;
    }
  }
  if (s.localization.fused.enabled) {
    const auto& f = s.localization.fused;
    out << "  fused       " << f.odometry_steps << " odometry steps (" << f.odometry_steps_lost << " lost), "
        << f.goal_corners_accepted << " of " << f.goal_corners_offered << " goal corners, " << f.poles_accepted
        << " of " << f.poles_offered << " pole bearings and " << f.compass_accepted
        << " of " << f.compass_offered << " compass headings accepted, " << f.gated << " gated, " << f.late
        << " late, " << f.too_old << " too old";
    if (f.fixes_offered > 0) out << ", " << f.fixes_accepted << " of " << f.fixes_offered << " paper-method fixes";
    if (f.candidates_offered > 0) {
      out << ", " << f.candidates_accepted << " of " << f.candidates_offered << " omni candidates' bearings";
    }
    if (f.widened > 0) out << ", widened " << f.widened << " times";
    if (f.stalls_discounted > 0) {
      out << ", " << std::setprecision(2) << f.travel_discounted_m << " m of travel taken back after "
          << f.stalls_discounted << " stalls";
    }
    out << "; " << f.frames << " frames read, " << f.frames_missed
        << " missed; health " << f.health;
    if (!f.health_message.empty()) out << " (" << f.health_message << ")";
    out << "\n";
    if (f.multi_hypothesis) {
      out << "  hypotheses  " << f.hypotheses << " at the end, " << f.spawned << " spawned, " << f.merged
          << " merged, " << f.pruned << " pruned; validity " << std::setprecision(2) << f.validity << "; "
          << f.goal_pair_fixes_accepted << " of " << f.goal_pair_fixes_offered << " goal-pair fixes accepted\n";
    }
  }
  if (s.vision.enabled) {
    const auto& v = s.vision;
    out << "vision        " << v.processed << " of " << v.frames << " frames processed";
    if (v.no_head_angles > 0) out << " (" << v.no_head_angles << " without head angles)";
    if (v.wrong_format > 0) out << " (" << v.wrong_format << " of the wrong format)";
    out << "; ball in " << v.ball_seen << ", goals " << v.goals_seen << ", poles " << v.poles_seen << " ("
        << v.poles_complete << " complete), beacon spots " << v.beacons_seen << "\n";
    if (v.scored && v.ball_in_view > 0) {
      out << "              ball found in " << v.ball_found_in_view << " of " << v.ball_in_view
          << " frames that showed it (" << std::setprecision(1)
          << 100.0 * static_cast<double>(v.ball_found_in_view) / static_cast<double>(v.ball_in_view) << "%), "
          << v.ball_seen_out_of_view << " false, " << v.ball_blurred << " more too blurred by the sweep; bearing RMSE " << std::setprecision(2) << v.ball_bearing_rmse_deg
          << " deg, distance RMSE " << std::setprecision(1) << 100.0 * v.ball_distance_rel_rmse
          << "%; head angles at capture off by " << std::setprecision(2) << v.head_angle_rmse_deg << " deg RMS\n";
    }
  }
  if (s.omni_vision.enabled) {
    const auto& v = s.omni_vision;
    out << "omni vision   " << v.processed << " of " << v.frames << " frames processed, " << v.corners << " L corners";
    if (v.scored && v.field_corners_in_view > 0) {
      out << "; the field's corners found in " << v.field_corners_found << " of " << v.field_corners_in_view
          << " sightings, " << std::setprecision(2) << v.corner_pixel_rmse_px << " px RMS, " << std::setprecision(3)
          << v.corner_floor_rmse_m << " m on the floor";
    }
    out << "\n";
  }
  if (s.front_codes.enabled) {
    const auto& c = s.front_codes;
    out << "front codes   " << c.decoded << " read in " << c.frames << " frames, " << c.accepted << " well formed";
    for (const auto& [reason, n] : c.rejected) out << ", " << n << " " << reason;
    out << "; " << c.not_on_map << " not on the map\n";
  }
  if (s.strategy.enabled) {
    const auto& g = s.strategy;
    out << "strategy      " << g.kind << " (" << g.planner << "): " << g.goals << (g.goals == 1 ? " goal" : " goals") << " in the "
        << g.attack_goal << " goal";
    if (g.goals > 0) out << " (" << std::setprecision(1) << g.seconds_per_goal << " s per goal)";
    out << ", " << g.own_goals << " own; ball taken " << g.balls_taken << " times, lost " << g.balls_lost << ", "
        << g.obstacle_stops << " sonar stops, " << g.stalls << " stalls (" << g.stalls_held << " truly held), " << g.no_progress << " detours for no progress, " << g.timeouts
        << " timeouts\n              time in";
    for (const auto& st : g.states) {
      if (st.entered > 0) out << ' ' << st.name << ' ' << std::setprecision(1) << st.seconds << " s";
    }
    out << "\n";
  }
  out << "match         drove " << std::setprecision(1) << s.distance_driven_m << " m, " << s.laps << " laps, "
      << s.wall_contacts << " wall contacts, ball held " << s.ball_held_s << " s";
  if (s.robot_contact_s > 0.0) out << ", against another robot " << s.robot_contact_s << " s";
  if (s.reverse_collision_s > 0.0) out << ", reverse collision " << s.reverse_collision_s << " s";
  if (s.lift_off_s > 0.0) out << ", lift-off " << s.lift_off_s << " s";
  out << "\n";
  if (s.route.enabled && s.route.stop_waypoints > 0) {
    const auto& r = s.route;
    out << "route         " << r.source << ": " << r.waypoints << " waypoints, " << r.stop_waypoints << " stops, "
        << (r.loop ? "looped" : r.finished ? "driven to its end" : "open, not finished") << "; " << r.stops_made
        << " stops made, " << r.stops_measured << " measured; the truth at them " << std::setprecision(3)
        << r.stop_position_error_mean_m << " m from the waypoint on average (worst " << r.stop_position_error_max_m
        << " m), heading off by " << std::setprecision(2) << r.stop_heading_error_max_deg << " deg at worst";
    if (r.landmark_turns > 0) out << " (" << r.landmark_turns << " turns toward landmarks)";
    out << "\n";
  }
  out << "\n";
  out << "devices\n";
  for (const auto& d : s.devices) {
    char line[200];
    std::snprintf(line, sizeof line, "  %-13s %-9s %-15s %-8s %8llu ops %6llu errors", d.role.c_str(),
                  d.backend.c_str(), d.kind.c_str(), d.health.c_str(), static_cast<unsigned long long>(d.operations),
                  static_cast<unsigned long long>(d.errors));
    out << line;
    if (!d.last_error.empty()) out << "  last: " << d.last_error;
    out << '\n';
  }
  // The timeline of health changes, when there was one: the first few, then a count.
  constexpr std::size_t kShown = 12;
  for (std::size_t i = 0; i < s.health_events.size() && i < kShown; ++i) {
    const auto& e = s.health_events[i];
    char line[160];
    std::snprintf(line, sizeof line, "  %9.3f s  %-13s %s -> %s", e.t_s, e.role.c_str(), e.from.c_str(), e.to.c_str());
    out << line;
    if (!e.message.empty()) out << ": " << e.message;
    out << '\n';
  }
  if (s.health_events.size() > kShown) {
    out << "  ... and " << (s.health_events.size() - kShown) << " more health changes (--summary has them all)\n";
  }
  if (s.recording.enabled) {
    const auto& r = s.recording;
    out << "\nrecorded      " << r.records << " records, " << r.stored_bytes << " bytes into " << r.file;
    if (r.frames > 0) {
      out << " (" << r.frames << " frames compressed " << std::setprecision(2)
          << static_cast<double>(r.frame_raw_bytes) / static_cast<double>(std::max<std::uint64_t>(1, r.frame_stored_bytes))
          << ":1)";
    }
    if (r.dropped > 0) out << "; " << r.dropped << " DROPPED (the queue was full: a replay will diverge)";
    out << "\n";
  }
  out << "\ntrace hash    " << s.trace_hash << "\n";
  if (s.replay.enabled) {
    const auto& r = s.replay;
    if (!r.log_complete) {
      out << "replay        of a log cut short (its run did not finish): no trace hash to compare\n";
    } else {
      out << "replay        " << (r.trace_hash_matches ? "the same trace hash as the recorded run"
                                                       : "a trace hash other than the recorded run's " + r.recorded_trace_hash)
          << "\n";
    }
    if (!r.divergence.empty()) out << "divergence    " << r.divergence << "\n";
  }
  return out.str();
}

}  // namespace touchline::boards
