#include "yade_ext/io/vtk_recorder.hpp"

#include <cstdio>
#include <filesystem>

#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/scene.hpp"

namespace fs = std::filesystem;

namespace yade_ext {
namespace {

std::string numbered(const char* stem, long step, const char* ext) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s_%06ld.%s", stem, step, ext);
  return buf;
}

std::string every_steps_error(long every_steps) {
  return "VTKRecorder.every_steps = " + std::to_string(every_steps) + " is invalid: must be >= 1";
}

/// Step number of a file named `<stem>_<digits>.<ext>`; false for any other name.
bool step_of(const std::string& file, long& step) {
  const std::string name = fs::path(file).filename().string();
  const std::size_t us = name.rfind('_'), dot = name.rfind('.');
  if (us == std::string::npos || dot == std::string::npos || dot <= us + 1) return false;
  const std::string digits = name.substr(us + 1, dot - us - 1);
  if (digits.find_first_not_of("0123456789") != std::string::npos) return false;
  step = std::stol(digits);
  return true;
}

}  // namespace

VTKRecorder::VTKRecorder(std::string directory, long every_steps_, bool binary_, bool contacts_, bool walls_,
                         bool append)
    : binary(binary_), contacts(contacts_), walls(walls_), directory_(std::move(directory)), append_(append) {
  // Report every problem at once.
  std::vector<std::string> problems;
  if (every_steps_ < 1) problems.push_back(every_steps_error(every_steps_));
  try {
    vtk_io::ensure_writable_directory(directory_, "VTKRecorder");
  } catch (const ParameterError& e) {
    problems.push_back(e.what());
  }
  if (!problems.empty()) {
    std::string all;
    for (std::size_t k = 0; k < problems.size(); ++k) all += (k ? "; " : "") + problems[k];
    throw ParameterError(all);
  }
  every_steps = every_steps_;
}

void VTKRecorder::set_every_steps(long n) {
  if (n < 1) throw ParameterError(every_steps_error(n));
  every_steps = n;
}

std::string VTKRecorder::particles_file(long step) { return numbered("particles", step, "vtu"); }
std::string VTKRecorder::contacts_file(long step) { return numbered("contacts", step, "vtu"); }
std::string VTKRecorder::walls_file(long step) { return numbered("walls", step, "vtp"); }

std::vector<long> VTKRecorder::steps() const {
  std::vector<long> out;
  for (const auto& e : particles_pvd_) out.push_back(e.first);
  return out;
}

void VTKRecorder::action(Scene& scene) {
  // every_steps is a public member of PeriodicEngine: a value set around the validated setter
  // must not silently disable the recorder.
  if (every_steps < 1) throw ParameterError(every_steps_error(every_steps));
  const long step = scene.step + 1;
  if (!due(step)) return;
  write(scene, step, scene.time + scene.dt);
}

void VTKRecorder::record(const Scene& scene) { write(scene, scene.step, scene.time); }

void VTKRecorder::load_existing(long first_step) {
  auto load = [&](const char* series, std::map<long, vtk_io::PvdEntry>& into) {
    for (const auto& e : vtk_io::read_pvd((fs::path(directory_) / series).string())) {
      long step = 0;
      if (step_of(e.file, step) && step < first_step) into[step] = e;
    }
  };
  load("particles.pvd", particles_pvd_);
  load("contacts.pvd", contacts_pvd_);
  load("walls.pvd", walls_pvd_);
}

void VTKRecorder::rewrite_pvd(const std::string& series,
                              const std::map<long, vtk_io::PvdEntry>& entries) const {
  std::vector<vtk_io::PvdEntry> list;
  list.reserve(entries.size());
  for (const auto& e : entries) list.push_back(e.second);
  vtk_io::write_pvd((fs::path(directory_) / series).string(), list);
}

void VTKRecorder::write(const Scene& scene, long step, double time) {
  if (first_write_) {
    if (append_) load_existing(step);
    first_write_ = false;
  }
  const vtk_io::WriteOptions options{binary};
  const fs::path dir(directory_);

  scene.particle_snapshot(particles_);
  // The displacement per second over the interval since the previous call; a repeated call for
  // the same time (record() right after the engine wrote that step) keeps the previous interval.
  const bool same_time =
      has_previous_ && time == previous_time_ && last_displacement_.size() == particles_.size();
  if (!same_time) {
    last_displacement_ =
        has_previous_ ? vtk_io::displacement_per_second(particles_, previous_phi_, time - previous_time_)
                      : std::vector<Real>(particles_.size(), 0.0);
    previous_phi_ = particles_.phi_unwrapped;
    previous_time_ = time;
    has_previous_ = true;
  }
  vtk_io::write_particles_vtu((dir / particles_file(step)).string(), particles_, last_displacement_, options);
  particles_pvd_[step] = {time, particles_file(step)};

  if (contacts) {
    scene.contact_snapshot(contacts_);
    vtk_io::write_contacts_vtu((dir / contacts_file(step)).string(), contacts_, options);
    contacts_pvd_[step] = {time, contacts_file(step)};
  }
  if (walls) {
    const vtk_io::WallExtent extent = vtk_io::wall_extent(particles_, scene.walls);
    vtk_io::write_walls_vtp((dir / walls_file(step)).string(), scene.walls, scene.wedge_angle(), extent,
                            options, wall_segments_per_turn);
    walls_pvd_[step] = {time, walls_file(step)};
  }
  // Collections last: a .pvd never lists a file that is not complete on disk.
  rewrite_pvd("particles.pvd", particles_pvd_);
  if (contacts) rewrite_pvd("contacts.pvd", contacts_pvd_);
  if (walls) rewrite_pvd("walls.pvd", walls_pvd_);
}

}  // namespace yade_ext
