#!/usr/bin/env node
// Independent check of evp-mavlink with node-mavlink (npm).
//   node check.js decode FILE   decode the MAVLink bytes in FILE, one line per valid packet:
//                               "msgid=<id> seq=<n> sysid=<n> compid=<n> field=value ..."
//                               (arrays comma-separated), then "crc_errors=<n> packets=<n>"
//   node check.js encode FILE   write reference autopilot messages (HEARTBEAT, SYS_STATUS,
//                               GPS_RAW_INT, ATTITUDE, LOCAL_POSITION_NED, DISTANCE_SENSOR)
//                               as MAVLink 2 frames to FILE
'use strict';
const fs = require('fs');
const { Readable } = require('stream');
const {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, minimal, common,
} = require('node-mavlink');

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };

function show(v) {
  if (Array.isArray(v)) return v.map(show).join(',');
  if (typeof v === 'bigint') return v.toString();
  if (typeof v === 'number' && Number.isNaN(v)) return 'NaN';
  return String(v);
}

function decode(file) {
  const bytes = fs.readFileSync(file);
  let crcErrors = 0;
  let packets = 0;
  const splitter = new MavLinkPacketSplitter({}, { onCrcError: () => { crcErrors++; } });
  const reader = Readable.from([bytes]).pipe(splitter).pipe(new MavLinkPacketParser());
  reader.on('data', (packet) => {
    packets++;
    const h = packet.header;
    const clazz = REGISTRY[h.msgid];
    let line = `msgid=${h.msgid} seq=${h.seq} sysid=${h.sysid} compid=${h.compid} len=${h.payloadLength}`;
    if (clazz) {
      const data = packet.protocol.data(packet.payload, clazz);
      for (const f of clazz.FIELDS) line += ` ${f.name}=${show(data[f.name])}`;
    }
    console.log(line);
  });
  reader.on('end', () => console.log(`crc_errors=${crcErrors} packets=${packets}`));
}

function encode(file) {
  const protocol = new MavLinkProtocolV2(1, 1);  // sysid 1, compid 1: the autopilot
  const out = [];
  let seq = 0;
  const add = (m) => out.push(protocol.serialize(m, seq++));

  const hb = new minimal.Heartbeat();
  hb.type = 2;            // MAV_TYPE_QUADROTOR
  hb.autopilot = 12;      // MAV_AUTOPILOT_PX4
  hb.baseMode = 128 | 1;  // armed, custom mode enabled
  hb.customMode = 0x04030000;
  hb.systemStatus = 4;    // active
  hb.mavlinkVersion = 3;
  add(hb);

  const ss = new common.SysStatus();
  ss.voltageBattery = 15650;  // mV
  ss.currentBattery = 1234;   // cA
  ss.batteryRemaining = 73;   // %
  ss.load = 250;
  add(ss);

  const gps = new common.GpsRawInt();
  gps.timeUsec = 123456789n;
  gps.fixType = 3;
  gps.lat = 520000000;   // 52.0 deg
  gps.lon = 50000000;    // 5.0 deg
  gps.alt = 10000;       // mm MSL
  gps.eph = 80;
  gps.epv = 120;
  gps.vel = 0;
  gps.cog = 0;
  gps.satellitesVisible = 14;
  gps.altEllipsoid = 57000;  // mm
  add(gps);

  const att = new common.Attitude();
  att.timeBootMs = 5000;
  att.roll = 0.1;
  att.pitch = -0.2;
  att.yaw = 1.2;
  att.rollspeed = 0.01;
  att.pitchspeed = 0.02;
  att.yawspeed = -0.03;
  add(att);

  const lp = new common.LocalPositionNed();
  lp.timeBootMs = 5001;
  lp.x = 1.5;
  lp.y = -2.5;
  lp.z = -7.25;
  lp.vx = 0.5;
  lp.vy = 0;
  lp.vz = -0.1;
  add(lp);

  const ds = new common.DistanceSensor();
  ds.timeBootMs = 5002;
  ds.minDistance = 10;
  ds.maxDistance = 4000;
  ds.currentDistance = 725;  // cm
  ds.type = 0;
  ds.id = 0;
  ds.orientation = 25;       // MAV_SENSOR_ROTATION_PITCH_270, facing down
  ds.covariance = 255;
  add(ds);

  fs.writeFileSync(file, Buffer.concat(out));
  console.log(`wrote ${out.length} packets to ${file}`);
}

const [mode, file] = process.argv.slice(2);
if (mode === 'decode' && file) decode(file);
else if (mode === 'encode' && file) encode(file);
else {
  console.error('usage: node check.js decode|encode FILE');
  process.exit(2);
}
