#include "cahsor/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace cahsor::sim {

namespace {

constexpr double kGravity = 9.81;
// The catch plane under the course (a vehicle that left it): plain soil.
constexpr double kCatchFriction = 0.8, kCatchRollingResistance = 0.02;
// The ground under a wheel is looked up again once the wheel has moved this far: the fields vary
// over decimetres and more, a tick moves a wheel 2.4 cm at most.
constexpr double kSurfaceRefresh = 0.02;
constexpr double kSettleS = 0.3;  // s at rest before t = 0
const char* const kWheelNames[4] = {"fl", "fr", "rl", "rr"};

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(9);
  o << v;
  return o.str();
}

}  // namespace

std::string mjcf_for(const VehicleParams& v, const Terrain& terrain, double dt,
                     std::array<double, 3> start) {
  const CourseParams& c = terrain.course();
  std::ostringstream x;
  x << "<mujoco model=\"hunter_se_course\">\n"
    << "  <compiler angle=\"radian\" autolimits=\"true\"/>\n"
    // Euler: joint damping is integrated implicitly; 2.2.2 has no implicitfast.
    << "  <option timestep=\"" << fmt(dt)
    << "\" integrator=\"Euler\" cone=\"elliptic\" gravity=\"0 0 " << -kGravity << "\"/>\n"
    << "  <size nconmax=\"100\" njmax=\"600\"/>\n"
    << "  <asset>\n";
  const double half = c.cell_size / 2.0;
  const int ncell = terrain.rows() * terrain.cols();
  for (int cell = 0; cell < ncell; ++cell) {
    x << "    <hfield name=\"hf" << cell << "\" nrow=\"" << terrain.hfield_n() << "\" ncol=\""
      << terrain.hfield_n() << "\" size=\"" << fmt(half) << ' ' << fmt(half) << ' '
      << fmt(terrain.hfield_range(cell)) << " 0.05\"/>\n";
  }
  x << "  </asset>\n  <worldbody>\n"
    // Terrain geoms: contype 2 / conaffinity 1; vehicle geoms: contype 1 / conaffinity 2, so
    // terrain touches vehicle but neither touches itself.
    << "    <geom name=\"catch\" type=\"plane\" pos=\"0 0 -0.3\" size=\"0 0 1\" friction=\"0.8\" "
       "contype=\"2\" conaffinity=\"1\"/>\n";
  // Every cell is a heightfield: micro-roughness everywhere, stones on rocks and gravel. Its
  // elevation runs from hfield_base (the geom's z) up by hfield_range.
  for (int cell = 0; cell < ncell; ++cell) {
    const double cx = (cell % terrain.cols()) * c.cell_size + half;
    const double cy = (cell / terrain.cols()) * c.cell_size + half;
    x << "    <geom name=\"cell" << cell << "\" type=\"hfield\" hfield=\"hf" << cell << "\" pos=\""
      << fmt(cx) << ' ' << fmt(cy) << ' ' << fmt(terrain.hfield_base(cell))
      << "\" friction=\"0.8 0.005 0.0001\" contype=\"2\" conaffinity=\"1\"/>\n";
  }
  const double r = v.wheel_radius;
  const double m_unsprung_parts = 0.3;  // suspension link + steering knuckle
  const double m_wheel = v.wheel_mass - m_unsprung_parts;
  const double m_chassis = v.mass - 4.0 * v.wheel_mass;
  // Chassis mass as a box between the wheels, from ground clearance to the roof.
  const double bl = v.length, bw = std::max(0.2, v.width - 2.0 * 0.07),
               bh = v.height - v.ground_clearance;
  const double ixx = m_chassis / 12.0 * (bw * bw + bh * bh);
  const double iyy = m_chassis / 12.0 * (bl * bl + bh * bh);
  const double izz = m_chassis / 12.0 * (bl * bl + bw * bw);
  // Wheels just touching: the springs carry their preload at rest, so the run starts settled.
  const double z0 = start[2] + r;
  // Spring preload: at rest the suspension sits in the middle of its travel.
  const double preload = m_chassis * kGravity / 4.0 / v.susp_stiffness;
  x << "    <body name=\"chassis\" pos=\"" << fmt(start[0]) << ' ' << fmt(start[1]) << ' '
    << fmt(z0) << "\" euler=\"0 0 " << fmt(start[2] == 0 ? 0 : 0) << "\">\n"
    << "      <freejoint name=\"root\"/>\n"
    << "      <inertial pos=\"" << fmt(v.com_x) << " 0 " << fmt(v.com_height - r) << "\" mass=\""
    << fmt(m_chassis) << "\" diaginertia=\"" << fmt(ixx) << ' ' << fmt(iyy) << ' ' << fmt(izz)
    << "\"/>\n"
    << "      <geom name=\"body\" type=\"box\" mass=\"0\" pos=\"0 0 "
    << fmt((v.ground_clearance + v.height) / 2.0 - r) << "\" size=\"" << fmt(bl / 2) << ' '
    << fmt(bw / 2) << ' ' << fmt(bh / 2)
    << "\" friction=\"0.6 0.005 0.0001\" contype=\"1\" "
       "conaffinity=\"2\"/>\n"
    << "      <site name=\"imu\" pos=\"0 0 " << fmt(v.com_height - r) << "\"/>\n"
    << "      <site name=\"rear_axle\" pos=\"" << fmt(-v.wheelbase / 2) << " 0 0\"/>\n";
  for (int w = 0; w < 4; ++w) {
    const bool front = w < 2;
    const double wx = front ? v.wheelbase / 2 : -v.wheelbase / 2;
    const double wy = (w % 2 == 0) ? v.track / 2 : -v.track / 2;
    const std::string n = kWheelNames[w];
    x << "      <body name=\"susp_" << n << "\" pos=\"" << fmt(wx) << ' ' << fmt(wy) << " 0\">\n"
      << "        <joint name=\"susp_" << n << "\" type=\"slide\" axis=\"0 0 1\" range=\""
      << fmt(-v.susp_travel) << ' ' << fmt(v.susp_travel) << "\" stiffness=\""
      << fmt(v.susp_stiffness) << "\" springref=\"" << fmt(-preload) << "\" damping=\""
      << fmt(v.susp_damping) << "\"/>\n"
      << "        <inertial pos=\"0 0 0\" mass=\"" << fmt(m_unsprung_parts * (front ? 0.5 : 1.0))
      << "\" diaginertia=\"0.0005 0.0005 0.0005\"/>\n";
    if (front) {
      x << "        <body name=\"knuckle_" << n << "\">\n"
        << "          <joint name=\"steer_" << n
        << "\" type=\"hinge\" axis=\"0 0 1\" range=\"-0.8 0.8\" damping=\"0.3\"/>\n"
        << "          <inertial pos=\"0 0 0\" mass=\"" << fmt(m_unsprung_parts * 0.5)
        << "\" diaginertia=\"0.0005 0.0005 0.0005\"/>\n";
    }
    x << "        <body name=\"wheel_" << n << "\">\n"
      << "          <joint name=\"spin_" << n
      << "\" type=\"hinge\" axis=\"0 1 0\" damping=\"0.01\"/>\n"
      // A sphere rolls on planes and heightfields alike and keeps the contact under the hub.
      << "          <geom name=\"tyre_" << n << "\" type=\"sphere\" size=\""
      << fmt(r)
      // No dynamic collisions: wheel-ground contacts come from the explicit frictionless pairs.
      << "\" mass=\"" << fmt(m_wheel) << "\" contype=\"0\" conaffinity=\"0\"/>\n"
      << "        </body>\n";
    if (front) x << "        </body>\n";
    x << "      </body>\n";
  }
  x << "    </body>\n";
  for (int w = 0; w < 4; ++w) {
    x << "    <body name=\"road_" << kWheelNames[w] << "\" mocap=\"true\" pos=\"" << fmt(start[0])
      << ' ' << fmt(start[1]) << " -1\">\n      <geom name=\"road_" << kWheelNames[w]
      << "\" type=\"plane\" size=\"0 0 1\" contype=\"0\" conaffinity=\"0\"/>\n    </body>\n";
  }
  x << "  </worldbody>\n  <contact>\n";
  // Wheel-ground: normal force only (condim 1), between each tyre and its own road plate: a
  // mocap plane that World::place_roads puts at the terrain point nearest the wheel, tangent to
  // the surface there (Terrain::wheel_contact). World::step adds the tyre's slip forces and sets
  // the pair's solref (the compliance) from the ground under the wheel.
  for (int w = 0; w < 4; ++w) {
    x << "    <pair geom1=\"tyre_" << kWheelNames[w] << "\" geom2=\"road_" << kWheelNames[w]
      << "\" condim=\"1\" solref=\"0.02 1\"/>\n";
  }
  x << "  </contact>\n  <actuator>\n"
    << "    <motor name=\"drive_rl\" joint=\"spin_rl\" ctrlrange=\"" << fmt(-v.wheel_torque_max)
    << ' ' << fmt(v.wheel_torque_max) << "\"/>\n"
    << "    <motor name=\"drive_rr\" joint=\"spin_rr\" ctrlrange=\"" << fmt(-v.wheel_torque_max)
    << ' ' << fmt(v.wheel_torque_max) << "\"/>\n"
    << "    <motor name=\"steer_l\" joint=\"steer_fl\" ctrlrange=\"-40 40\"/>\n"
    << "    <motor name=\"steer_r\" joint=\"steer_fr\" ctrlrange=\"-40 40\"/>\n"
    << "  </actuator>\n  <sensor>\n"
    << "    <accelerometer name=\"acc\" site=\"imu\"/>\n"
    << "    <gyro name=\"gyro\" site=\"imu\"/>\n"
    << "  </sensor>\n</mujoco>\n";
  return x.str();
}

World::World(const SimConfig& cfg, const Terrain& terrain) : v_(cfg.vehicle), terrain_(terrain) {
  std::array<double, 3> start = cfg.course.start;
  const std::string xml = mjcf_for(v_, terrain_, cfg.course.physics_dt,
                                   {start[0], start[1], terrain_.height_at(start[0], start[1])});
  // MuJoCo 2.2 loads XML from a file name: hand it an in-memory virtual file.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "hunter_se_course.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("mujoco: cannot create virtual MJCF file");
  }
  const int idx = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1024] = {0};
  model_ = mj_loadXML(name, vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (model_ == nullptr) throw std::runtime_error(std::string("mujoco: MJCF rejected: ") + err);
  // Heightfield elevation comes from the generated terrain, not from files.
  for (int h = 0; h < model_->nhfield; ++h) {
    const char* hname = model_->names + model_->name_hfieldadr[h];
    const int cell = std::atoi(hname + 2);
    const auto& src = terrain_.hfield(cell);
    std::copy(src.begin(), src.end(), model_->hfield_data + model_->hfield_adr[h]);
  }
  data_ = mj_makeData(model_);
  // Initial heading: rotate the free joint's quaternion about z.
  const double yaw = start[2];
  data_->qpos[3] = std::cos(yaw / 2);
  data_->qpos[6] = std::sin(yaw / 2);
  auto id = [&](mjtObj t, const std::string& n) {
    const int i = mj_name2id(model_, t, n.c_str());
    if (i < 0) throw std::runtime_error("mujoco: missing " + n);
    return i;
  };
  chassis_body_ = id(mjOBJ_BODY, "chassis");
  chassis_geom_ = id(mjOBJ_GEOM, "body");
  imu_site_ = id(mjOBJ_SITE, "imu");
  rear_site_ = id(mjOBJ_SITE, "rear_axle");
  for (int w = 0; w < 4; ++w) {
    wheel_geom_[w] = id(mjOBJ_GEOM, std::string("tyre_") + kWheelNames[w]);
    q_susp_[w] = model_->jnt_qposadr[id(mjOBJ_JOINT, std::string("susp_") + kWheelNames[w])];
    wheel_body_[w] = id(mjOBJ_BODY, std::string("wheel_") + kWheelNames[w]);
  }
  q_steer_l_ = model_->jnt_qposadr[id(mjOBJ_JOINT, "steer_fl")];
  q_steer_r_ = model_->jnt_qposadr[id(mjOBJ_JOINT, "steer_fr")];
  v_steer_l_ = model_->jnt_dofadr[id(mjOBJ_JOINT, "steer_fl")];
  v_steer_r_ = model_->jnt_dofadr[id(mjOBJ_JOINT, "steer_fr")];
  v_spin_rl_ = model_->jnt_dofadr[id(mjOBJ_JOINT, "spin_rl")];
  v_spin_rr_ = model_->jnt_dofadr[id(mjOBJ_JOINT, "spin_rr")];
  act_rl_ = id(mjOBJ_ACTUATOR, "drive_rl");
  act_rr_ = id(mjOBJ_ACTUATOR, "drive_rr");
  act_sl_ = id(mjOBJ_ACTUATOR, "steer_l");
  act_sr_ = id(mjOBJ_ACTUATOR, "steer_r");
  for (int w = 0; w < 4; ++w) {
    const std::string road = std::string("road_") + kWheelNames[w];
    road_geom_[w] = id(mjOBJ_GEOM, road);
    road_mocap_[w] = model_->body_mocapid[id(mjOBJ_BODY, road)];
    wheel_pair_[w] = -1;
    for (int p = 0; p < model_->npair; ++p) {  // the compiler may have swapped geom1 and geom2
      const int g1 = model_->pair_geom1[p], g2 = model_->pair_geom2[p];
      if ((g1 == wheel_geom_[w] && g2 == road_geom_[w]) ||
          (g2 == wheel_geom_[w] && g1 == road_geom_[w]))
        wheel_pair_[w] = p;
    }
    if (road_mocap_[w] < 0 || wheel_pair_[w] < 0)
      throw std::runtime_error("mujoco: road plate of wheel " + road + " missing");
  }
  s_acc_ = model_->sensor_adr[id(mjOBJ_SENSOR, "acc")];
  s_gyro_ = model_->sensor_adr[id(mjOBJ_SENSOR, "gyro")];
  mj_forward(model_, data_);
  refresh_surfaces(true);
  place_roads();
  mj_forward(model_, data_);
  // Settle on the ground before the clock starts: on rough ground the four wheels do not all
  // touch at the nominal start height, and the run would begin with a drop.
  brake_ = true;
  for (double t = 0; t < kSettleS; t += model_->opt.timestep)
    step();
  brake_ = false;
  data_->time = 0;
  truth_.odometer = {0, 0};
  mj_forward(model_, data_);
  update_truth();
}

World::~World() {
  if (data_ != nullptr) mj_deleteData(data_);
  if (model_ != nullptr) mj_deleteModel(model_);
}

void World::set_targets(double speed, double steer_inner) {
  v_target_ = std::clamp(speed, -v_.max_speed, v_.max_speed);
  steer_target_ = std::clamp(steer_inner, -v_.max_steer_inner, v_.max_steer_inner);
}

void World::step() {
  const double dt = model_->opt.timestep;
  // Speed set-point ramp: accelerate at most max_accel, brake at most max_decel.
  const double want = brake_ ? 0.0 : v_target_;
  const bool slowing = std::abs(want) < std::abs(v_ref_) || want * v_ref_ < 0;
  const double lim = (slowing ? v_.max_decel : v_.max_accel) * dt;
  v_ref_ += std::clamp(want - v_ref_, -lim, lim);
  steer_ref_ += std::clamp(steer_target_ - steer_ref_, -v_.steer_rate * dt, v_.steer_rate * dt);

  // Ackermann: the commanded angle is the inner wheel's; the outer wheel turns less so both
  // axes meet on the rear-axle line (cot δo − cot δi = T/L).
  const double L = v_.wheelbase, T = v_.track;
  double dl = 0, dr = 0, kappa = 0;
  if (std::abs(steer_ref_) > 1e-6) {
    const double di = std::abs(steer_ref_);
    const double dout = std::atan(L / (L / std::tan(di) + T));
    const double radius = L / std::tan(di) + T / 2;  // rear-axle centre
    if (steer_ref_ > 0) {
      dl = di;
      dr = dout;
      kappa = 1.0 / radius;
    } else {
      dr = -di;
      dl = -dout;
      kappa = -1.0 / radius;
    }
  }
  auto steer_torque = [&](int q, int dof, double target) {
    return v_.steer_kp * (target - data_->qpos[q]) - v_.steer_kd * data_->qvel[dof];
  };
  data_->ctrl[act_sl_] = std::clamp(steer_torque(q_steer_l_, v_steer_l_, dl), -40.0, 40.0);
  data_->ctrl[act_sr_] = std::clamp(steer_torque(q_steer_r_, v_steer_r_, dr), -40.0, 40.0);
  // Electronic differential on the two rear motors, each with its own speed loop.
  const double r = v_.wheel_radius;
  const double wl = v_ref_ * (1.0 - kappa * T / 2) / r, wr = v_ref_ * (1.0 + kappa * T / 2) / r;
  const double tmax = v_.wheel_torque_max;
  data_->ctrl[act_rl_] = std::clamp(v_.drive_kv * (wl - data_->qvel[v_spin_rl_]), -tmax, tmax);
  data_->ctrl[act_rr_] = std::clamp(v_.drive_kv * (wr - data_->qvel[v_spin_rr_]), -tmax, tmax);

  refresh_surfaces(false);
  place_roads();
  apply_tyre_forces();
  mj_step(model_, data_);
  const double om_l = data_->qvel[v_spin_rl_], om_r = data_->qvel[v_spin_rr_];
  truth_.odometer[0] += om_l * r * dt;
  truth_.odometer[1] += om_r * r * dt;
  update_truth();
}

void World::refresh_surfaces(bool force) {
  for (int w = 0; w < 4; ++w) {
    const mjtNum* c = data_->xpos + 3 * wheel_body_[w];
    auto& last = wheel_probe_[w];
    if (!force && std::hypot(c[0] - last[0], c[1] - last[1]) < kSurfaceRefresh) continue;
    last = {c[0], c[1]};
    const SurfaceProps& p = wheel_surface_[w] = terrain_.surface_at(c[0], c[1]);
    // Compliance: the contact's time constant and damping ratio follow the ground under it.
    model_->pair_solref[mjNREF * wheel_pair_[w]] = p.contact_timeconst;
    model_->pair_solref[mjNREF * wheel_pair_[w] + 1] = p.contact_dampratio;
  }
  const mjtNum* b = data_->xpos + 3 * chassis_body_;
  if (force || std::hypot(b[0] - centre_probe_[0], b[1] - centre_probe_[1]) >= kSurfaceRefresh) {
    centre_probe_ = {b[0], b[1]};
    centre_surface_ = terrain_.surface_at(b[0], b[1]);
  }
}

void World::place_roads() {
  // Wheel centres of the last step (0.5 ms, at most 2.4 mm, behind): the plate is a plane, the
  // lag only moves the point where it touches the surface.
  for (int w = 0; w < 4; ++w) {
    const mjtNum* c = data_->xpos + 3 * wheel_body_[w];
    const GroundContact g = terrain_.wheel_contact(c[0], c[1], c[2], v_.wheel_radius);
    on_course_[w] = g.on_course;
    mjtNum* pos = data_->mocap_pos + 3 * road_mocap_[w];
    mjtNum* quat = data_->mocap_quat + 4 * road_mocap_[w];
    for (int k = 0; k < 3; ++k)
      pos[k] = g.point[static_cast<std::size_t>(k)];
    // The rotation taking z to the normal: about z x n by acos(n_z).
    const double nx = g.normal[0], ny = g.normal[1], nz = g.normal[2];
    const double s = std::hypot(nx, ny);
    if (s < 1e-12) {
      quat[0] = 1;
      quat[1] = quat[2] = quat[3] = 0;
      continue;
    }
    const double half = 0.5 * std::atan2(s, nz);
    quat[0] = std::cos(half);
    quat[1] = -ny / s * std::sin(half);
    quat[2] = nx / s * std::sin(half);
    quat[3] = 0;
  }
}

void World::apply_tyre_forces() {
  // Contacts and their normal forces are those of the last step (one step of lag, 1 ms).
  mju_zero(data_->qfrc_applied, model_->nv);
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    int w = -1, ground = -1;
    for (int k = 0; k < 4; ++k) {
      if (c.geom1 == wheel_geom_[k]) {
        w = k;
        ground = c.geom2;
      }
      if (c.geom2 == wheel_geom_[k]) {
        w = k;
        ground = c.geom1;
      }
    }
    if (w < 0) continue;
    mjtNum f6[6];
    mj_contactForce(model_, data_, i, f6);
    const double normal = f6[0];
    if (normal <= 0) continue;
    const int body = wheel_body_[w];
    const mjtNum* centre = data_->xpos + 3 * body;
    mjtNum n[3] = {c.frame[0], c.frame[1], c.frame[2]};
    if ((centre[0] - c.pos[0]) * n[0] + (centre[1] - c.pos[1]) * n[1] +
            (centre[2] - c.pos[2]) * n[2] <
        0) {
      mju_scl3(n, n, -1);
    }
    mjtNum vel[6];
    mj_objectVelocity(model_, data_, mjOBJ_BODY, body, vel, 0);  // [angular, linear], world axes
    mjtNum r[3] = {c.pos[0] - centre[0], c.pos[1] - centre[1], c.pos[2] - centre[2]}, wr[3];
    mju_cross(wr, vel, r);
    mjtNum slip[3] = {vel[3] + wr[0], vel[4] + wr[1], vel[5] + wr[2]};
    const double sn = mju_dot3(slip, n);
    for (int k = 0; k < 3; ++k)
      slip[k] -= sn * n[k];
    // Saturating slip curve: linear (cornering / slip stiffness) for small slip, mu N when sliding.
    const double speed = mju_norm3(vel + 3);
    const double v0 = std::max(v_.tyre_slip_min, v_.tyre_slip_ratio * speed);
    if (ground != road_geom_[w]) continue;
    const bool terrain = on_course_[w];
    const double mu = terrain ? wheel_surface_[w].friction : kCatchFriction;
    const double scale = -mu * normal / std::sqrt(mju_dot3(slip, slip) + v0 * v0);
    mjtNum force[3] = {scale * slip[0], scale * slip[1], scale * slip[2]};
    // Rolling resistance against the wheel's heading, at the hub.
    const mjtNum* R = data_->xmat + 9 * body;
    mjtNum fwd[3] = {R[0], R[3], R[6]};
    const double fn = mju_dot3(fwd, n);
    for (int k = 0; k < 3; ++k)
      fwd[k] -= fn * n[k];
    mju_normalize3(fwd);
    const double vf = mju_dot3(vel + 3, fwd);
    const double crr = terrain ? wheel_surface_[w].rolling_resistance : kCatchRollingResistance;
    const double rr = -crr * normal * std::tanh(vf / 0.1);
    mjtNum zero[3] = {0, 0, 0};
    mj_applyFT(model_, data_, force, zero, c.pos, body, data_->qfrc_applied);
    mjtNum frr[3] = {rr * fwd[0], rr * fwd[1], rr * fwd[2]};
    mj_applyFT(model_, data_, frr, zero, centre, body, data_->qfrc_applied);
  }
}

void World::reset(double x, double y, double yaw) {
  mju_copy(data_->qpos, model_->qpos0, model_->nq);
  mju_zero(data_->qvel, model_->nv);
  mju_zero(data_->ctrl, model_->nu);
  mju_zero(data_->qfrc_applied, model_->nv);
  data_->qpos[0] = x;
  data_->qpos[1] = y;
  data_->qpos[2] = terrain_.height_at(x, y) + v_.wheel_radius + 0.02;
  data_->qpos[3] = std::cos(yaw / 2);
  data_->qpos[4] = data_->qpos[5] = 0;
  data_->qpos[6] = std::sin(yaw / 2);
  v_ref_ = steer_ref_ = v_target_ = steer_target_ = 0;
  mj_forward(model_, data_);
  refresh_surfaces(true);
  place_roads();
  mj_forward(model_, data_);
  update_truth();
}

void World::update_truth() {
  TruthState& s = truth_;
  s.t = data_->time;
  const mjtNum* p = data_->xpos + 3 * chassis_body_;
  s.pos = {p[0], p[1], p[2]};
  const mjtNum* q = data_->xquat + 4 * chassis_body_;
  s.quat = {q[0], q[1], q[2], q[3]};
  const double w = q[0], qx = q[1], qy = q[2], qz = q[3];
  s.roll = std::atan2(2 * (w * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy));
  s.pitch = std::asin(std::clamp(2 * (w * qy - qz * qx), -1.0, 1.0));
  s.yaw = std::atan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz));
  const mjtNum* R = data_->xmat + 9 * chassis_body_;  // body -> world, row-major
  mjtNum vel[6];
  // Linear velocity of the chassis origin in world frame (flg_local = 0), then rotate to body.
  mj_objectVelocity(model_, data_, mjOBJ_BODY, chassis_body_, vel, 0);
  s.vel_world = {vel[3], vel[4], vel[5]};
  auto to_body = [&](const mjtNum* vw) {
    return Vec3{R[0] * vw[0] + R[3] * vw[1] + R[6] * vw[2],
                R[1] * vw[0] + R[4] * vw[1] + R[7] * vw[2],
                R[2] * vw[0] + R[5] * vw[1] + R[8] * vw[2]};
  };
  s.vel_body = to_body(vel + 3);
  mj_objectVelocity(model_, data_, mjOBJ_SITE, rear_site_, vel, 1);  // local frame
  s.rear_axle_vel_body = {vel[3], vel[4], vel[5]};
  const mjtNum* g = data_->sensordata + s_gyro_;
  s.gyro = {g[0], g[1], g[2]};
  const mjtNum* a = data_->sensordata + s_acc_;
  s.accel = {a[0], a[1], a[2]};
  s.rear_omega = {data_->qvel[v_spin_rl_], data_->qvel[v_spin_rr_]};
  s.rear_torque = {data_->ctrl[act_rl_], data_->ctrl[act_rr_]};
  s.steer_torque = data_->ctrl[act_sl_];
  s.speed = 0.5 * (s.rear_omega[0] + s.rear_omega[1]) * v_.wheel_radius;
  const double sl = data_->qpos[q_steer_l_], sr = data_->qpos[q_steer_r_];
  s.steer_inner = std::abs(sl) >= std::abs(sr) ? sl : sr;
  int on = 0;
  bool chassis = false;
  s.wheel_load = {0, 0, 0, 0};
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    for (int wg = 0; wg < 4; ++wg) {
      if (c.geom1 != wheel_geom_[wg] && c.geom2 != wheel_geom_[wg]) continue;
      mjtNum f6[6];
      mj_contactForce(model_, data_, i, f6);
      s.wheel_load[static_cast<std::size_t>(wg)] += std::max(0.0, f6[0]);
    }
    if (c.dist > 0.003) continue;
    for (int wg = 0; wg < 4; ++wg) {
      if (c.geom1 == wheel_geom_[wg] || c.geom2 == wheel_geom_[wg]) on |= 1 << wg;
    }
    if (c.geom1 == chassis_geom_ || c.geom2 == chassis_geom_) chassis = true;
  }
  for (int k = 0; k < 4; ++k)
    s.susp[k] = data_->qpos[q_susp_[k]];
  s.wheel_surface = wheel_surface_;
  s.centre_surface = centre_surface_;
  s.wheel_contact_mask = on;
  s.wheels_on_ground = __builtin_popcount(static_cast<unsigned>(on));
  s.chassis_contact = chassis;
}

}  // namespace cahsor::sim
