<?xml version="1.0"?>
<!-- The boat's MAVLink2 dialect: common.xml plus one sample per control tick
     (firmware -> companion) and one command per sample (companion -> firmware).
     C headers and the Python module are generated from this file by
     pymavlink's mavgen at build time (tools/gen_mavlink.py); never edit output. -->
<mavlink>
  <include>common.xml</include>
  <version>1</version>
  <dialect>0</dialect>
  <enums>
    <enum name="ASV_FAILSAFE" bitmask="true">
      <description>Why the firmware holds the thrusters at neutral (several may hold at once).</description>
      <entry value="1" name="ASV_FAILSAFE_NOT_ARMED"><description>Not armed.</description></entry>
      <entry value="2" name="ASV_FAILSAFE_HEARTBEAT_LOST"><description>No companion heartbeat within the heartbeat timeout.</description></entry>
      <entry value="4" name="ASV_FAILSAFE_COMMAND_STALE"><description>No fresh ASV_COMMAND within the command timeout.</description></entry>
      <entry value="8" name="ASV_FAILSAFE_GNSS_LOST"><description>No GNSS fix within the GNSS timeout.</description></entry>
      <entry value="16" name="ASV_FAILSAFE_SBES_SILENT"><description>No echosounder reading within the SBES timeout.</description></entry>
      <entry value="32" name="ASV_FAILSAFE_LOOP_STALL"><description>The control loop ran late repeatedly (FS_STALL_N ticks), or the output guard found it silent for 200 ms.</description></entry>
      <entry value="64" name="ASV_FAILSAFE_BATTERY_LOW"><description>The battery below BATT_FS_V (or not sensed while BATT_FS_V is set).</description></entry>
      <entry value="512" name="ASV_FAILSAFE_LATCHED_HEARTBEAT_LOST"><description>Latched (bit 2 shifted by 8): the heartbeat failsafe happened while armed; thrust stays neutral until the companion arms again, the explicit resume.</description></entry>
      <entry value="2048" name="ASV_FAILSAFE_LATCHED_GNSS_LOST"><description>Latched GNSS failsafe (bit 8 shifted by 8).</description></entry>
      <entry value="4096" name="ASV_FAILSAFE_LATCHED_SBES_SILENT"><description>Latched echosounder failsafe (bit 16 shifted by 8).</description></entry>
      <entry value="8192" name="ASV_FAILSAFE_LATCHED_LOOP_STALL"><description>Latched loop-stall failsafe (bit 32 shifted by 8).</description></entry>
      <entry value="16384" name="ASV_FAILSAFE_LATCHED_BATTERY_LOW"><description>Latched battery failsafe (bit 64 shifted by 8).</description></entry>
    </enum>
  </enums>
  <messages>
    <message id="43000" name="ASV_SAMPLE">
      <description>One sample per control tick: the echosounder reading, the GNSS fix, the compass heading and the thrust applied, stamped with firmware time. The companion runs the belief and the policy once per sample and answers with ASV_COMMAND naming its seq.</description>
      <field type="uint64_t" name="time_us" units="us">Firmware time of the control tick.</field>
      <field type="uint64_t" name="depth_time_us" units="us">Firmware time the depth reading was received (0: none yet).</field>
      <field type="uint64_t" name="fix_time_us" units="us">Firmware time the GNSS fix was received (0: none yet).</field>
      <field type="uint32_t" name="seq">Sample number, +1 per tick.</field>
      <field type="int32_t" name="lat" units="degE7">Latitude of the fix.</field>
      <field type="int32_t" name="lon" units="degE7">Longitude of the fix.</field>
      <field type="float" name="depth_m" units="m">Depth below the transducer; NaN when there is no reading.</field>
      <field type="float" name="speed_mps" units="m/s">GNSS speed over ground.</field>
      <field type="float" name="course_deg" units="deg">GNSS course over ground, 0 = north, clockwise.</field>
      <field type="float" name="hdop">GNSS horizontal dilution of precision.</field>
      <field type="uint32_t" name="command_latency_us" units="us">Firmware time from the sample a command answered to that command's arrival (last command).</field>
      <field type="uint16_t" name="pwm_left_us" units="us">Pulse width applied to the left thruster this tick.</field>
      <field type="uint16_t" name="pwm_right_us" units="us">Pulse width applied to the right thruster this tick.</field>
      <field type="uint16_t" name="failsafe" enum="ASV_FAILSAFE" display="bitmask">Failsafes holding the thrusters at neutral: the conditions live now in the low byte, those latched while armed in the high byte (held until the companion arms again).</field>
      <field type="uint16_t" name="loop_overruns">Task runs that overran their time budget since boot (all tasks).</field>
      <field type="uint8_t" name="depth_confidence" units="%">Echosounder confidence of the reading (NMEA sounders: 100).</field>
      <field type="uint8_t" name="depth_fresh">1 if the reading arrived since the previous sample, else 0 (a reading is never reported fresh twice).</field>
      <field type="uint8_t" name="fix_type" enum="GPS_FIX_TYPE">GNSS fix type.</field>
      <field type="uint8_t" name="satellites">Satellites used in the fix.</field>
      <extensions/>
      <field type="uint32_t" name="depth_interval_us" units="us">Firmware time between the last two echosounder readings (0: fewer than two yet): the sounder's real rate and jitter, which the samples alone cannot show.</field>
      <field type="float" name="heading_deg" units="deg">Compass heading of the bow, 0 = true north, clockwise (the sensor's heading plus COMPASS_OFS); NaN when the boat has no compass or its last reading is older than COMPASS_MS.</field>
      <field type="uint64_t" name="heading_time_us" units="us">Firmware time of the compass reading (0: none yet).</field>
      <field type="uint8_t" name="heading_calibration">The compass's magnetometer calibration, 0 (none) to 3 (full), as the sensor reports it; 0 without a compass.</field>
    </message>
    <message id="43001" name="ASV_COMMAND">
      <description>The companion's command for one sample: normalized surge and yaw-rate demand, mixed into differential thrust by the firmware.</description>
      <field type="uint32_t" name="sample_seq">ASV_SAMPLE.seq this command answers.</field>
      <field type="float" name="surge">Surge demand in [-1, 1] (forward positive).</field>
      <field type="float" name="yaw_rate">Yaw-rate demand in [-1, 1] (counter-clockwise, i.e. left, positive).</field>
      <field type="uint8_t" name="target_system">System ID.</field>
      <field type="uint8_t" name="target_component">Component ID.</field>
    </message>
  </messages>
</mavlink>
