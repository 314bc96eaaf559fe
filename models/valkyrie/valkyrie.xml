<mujoco model="valkyrie">
  <compiler angle="radian"/>

  <option integrator="implicitfast"/>

  <size nuser_jnt="1"/>

  <worldbody>
    <body name="pelvis" pos="0 0 1.175">
      <inertial pos="-0.0053 -0.0035 -0.0036" quat="0.996269 0.0727171 -0.0462335 0.00474809" mass="8.22" diaginertia="0.119005 0.0982777 0.0832278"/>
      <joint name="floating_base" type="free"/>
      <geom name="pelvis_box" size="0.1 0.15 0.08" pos="-0.01 0 -0.05" type="box" contype="2" rgba="0.85 0.85 0.88 1" mass="0"/>
      <site name="pelvis_imu" size="0.01" pos="0 0 -0.1082"/>
      <body name="leftHipYawLink" pos="0 0.1016 -0.1853">
        <inertial pos="0.0218 -0.0013 0.0387" mass="2.39" diaginertia="0.01726 0.01487 0.01124"/>
        <joint name="leftHipYaw" range="-0.4141 1.1" armature="0.05" damping="0.1" limited="true" user="5.89"/>
        <body name="leftHipRollLink">
          <inertial pos="0.013 0.0076 -0.0159" quat="0.281861 0.652384 0.452457 0.538733" mass="3.665" diaginertia="0.00976058 0.0079855 0.00579892"/>
          <joint name="leftHipRoll" range="-0.467 0.5515" armature="0.05" damping="0.1" axis="1 0 0" limited="true" user="7"/>
          <body name="leftHipPitchLink" pos="0 0 -0.0609">
            <inertial pos="0.0167 0.0914 -0.2079" quat="0.707387 -0.0080256 -0.00399607 0.706769" mass="10.2" diaginertia="0.256908 0.240863 0.0232095"/>
            <joint name="leftHipPitch" range="-2.42 1.619" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="6.11"/>
            <geom name="left_thigh" size="0.07 0.216255" pos="5e-05 0.01805 -0.2155" quat="0.999127 0.0417697 -0.000115705 0" type="capsule" contype="2" rgba="0.75 0.75 0.78 1" mass="0"/>
            <body name="leftKneePitchLink" pos="0.0001 0.0361 -0.431">
              <inertial pos="-0.0222 0.0017 -0.1894" quat="0.714805 -0.0013045 -0.00421775 0.69931" mass="6.2" diaginertia="0.0915835 0.0869423 0.0140142"/>
              <joint name="leftKneePitch" range="-0.083 2.057" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="6.11"/>
              <geom name="left_shank" size="0.055 0.203214" pos="-0.0051 0 -0.20315" quat="0.999921 0 0.0125493 0" type="capsule" contype="2" rgba="0.75 0.75 0.78 1" mass="0"/>
              <body name="leftAnklePitchLink" pos="-0.0102 0 -0.4063">
                <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.03" diaginertia="7.015e-06 4.377e-06 4.322e-06"/>
                <joint name="leftAnklePitch" range="-0.93 0.65" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="11"/>
                <body name="leftFoot">
                  <inertial pos="0.0377 0.0052 -0.0476" quat="-0.0107261 0.738216 -0.0265754 0.673955" mass="2.27" diaginertia="0.0209017 0.0177857 0.00611162"/>
                  <joint name="leftAnkleRoll" range="-0.4 0.4" armature="0.05" damping="0.1" axis="1 0 0" limited="true" user="11"/>
                  <geom name="left_foot" size="0.135 0.08 0.032" pos="0.045 0 -0.056" type="box" contype="2" friction="1.5" rgba="0.3 0.3 0.35 1" mass="0"/>
                  <geom name="left_sole" size="0.135 0.08 0.002" pos="0.045 0 -0.09" type="box" contype="2" friction="1.5" rgba="0.1 0.1 0.1 1" mass="0"/>
                  <site name="left_foot_ft" size="0.01"/>
                  <site name="left_sole_centre" size="0.01" pos="0.0189 0 -0.092"/>
                  <body name="leftCOP_Frame" pos="0.0189 0 -0.0783">
                    <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.1" diaginertia="0.000125 8.333e-05 8.333e-05"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="rightHipYawLink" pos="0 -0.1016 -0.1853">
        <inertial pos="0.0218 0.0013 0.0387" mass="2.39" diaginertia="0.01726 0.01487 0.01124"/>
        <joint name="rightHipYaw" range="-1.1 0.4141" armature="0.05" damping="0.1" limited="true" user="5.89"/>
        <body name="rightHipRollLink">
          <inertial pos="0.013 -0.0076 -0.0159" quat="0.538733 0.452457 0.652384 0.281861" mass="3.665" diaginertia="0.00976058 0.0079855 0.00579892"/>
          <joint name="rightHipRoll" range="-0.5515 0.467" armature="0.05" damping="0.1" axis="1 0 0" limited="true" user="7"/>
          <body name="rightHipPitchLink" pos="0 0 -0.0609">
            <inertial pos="0.0167 -0.0914 -0.2079" quat="0.706769 -0.00399607 -0.0080256 0.707387" mass="10.2" diaginertia="0.256908 0.240863 0.0232095"/>
            <joint name="rightHipPitch" range="-2.42 1.619" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="6.11"/>
            <geom name="right_thigh" size="0.07 0.216255" pos="5e-05 -0.01805 -0.2155" quat="0.999127 -0.0417697 -0.000115705 0" type="capsule" contype="2" rgba="0.75 0.75 0.78 1" mass="0"/>
            <body name="rightKneePitchLink" pos="0.0001 -0.0361 -0.431">
              <inertial pos="-0.0222 0.0017 -0.1894" quat="0.714805 -0.0013045 -0.00421775 0.69931" mass="6.2" diaginertia="0.0915835 0.0869423 0.0140142"/>
              <joint name="rightKneePitch" range="-0.083 2.057" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="6.11"/>
              <geom name="right_shank" size="0.055 0.203214" pos="-0.0051 0 -0.20315" quat="0.999921 0 0.0125493 0" type="capsule" contype="2" rgba="0.75 0.75 0.78 1" mass="0"/>
              <body name="rightAnklePitchLink" pos="-0.0102 0 -0.4063">
                <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.03" diaginertia="7.015e-06 4.377e-06 4.322e-06"/>
                <joint name="rightAnklePitch" range="-0.93 0.65" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="11"/>
                <body name="rightFoot">
                  <inertial pos="0.0377 0.0052 -0.0476" quat="-0.0107261 0.738216 -0.0265754 0.673955" mass="2.27" diaginertia="0.0209017 0.0177857 0.00611162"/>
                  <joint name="rightAnkleRoll" range="-0.4 0.4" armature="0.05" damping="0.1" axis="1 0 0" limited="true" user="11"/>
                  <geom name="right_foot" size="0.135 0.08 0.032" pos="0.045 0 -0.056" type="box" contype="2" friction="1.5" rgba="0.3 0.3 0.35 1" mass="0"/>
                  <geom name="right_sole" size="0.135 0.08 0.002" pos="0.045 0 -0.09" type="box" contype="2" friction="1.5" rgba="0.1 0.1 0.1 1" mass="0"/>
                  <site name="right_foot_ft" size="0.01"/>
                  <site name="right_sole_centre" size="0.01" pos="0.0189 0 -0.092"/>
                  <body name="rightCOP_Frame" pos="0.0189 0 -0.0783">
                    <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.1" diaginertia="0.000125 8.333e-05 8.333e-05"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="torsoYawLink">
        <inertial pos="0 0 -0.01" quat="-0.0345702 0.707502 0.0340839 0.705042" mass="0.5" diaginertia="0.00107801 0.000620414 0.00060828"/>
        <joint name="torsoYaw" range="-1.329 1.181" armature="0.05" damping="0.1" limited="true" user="5.89"/>
        <body name="torsoPitchLink" pos="0.0419 0 0">
          <inertial pos="0 0 0.005" quat="0.691369 0.691369 0.148356 -0.148356" mass="0.1" diaginertia="3.08351e-05 2.77749e-05 2.127e-05"/>
          <joint name="torsoPitch" range="-0.13 0.666" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="9"/>
          <body name="torso" pos="0 0 0.0203">
            <inertial pos="-0.0955 -0.0033 0.2431" quat="0.69115 -0.157142 -0.162628 0.686418" mass="39.47" diaginertia="1.01102 0.903401 0.748282"/>
            <joint name="torsoRoll" range="-0.23 0.255" armature="0.05" damping="0.1" axis="1 0 0" limited="true" user="9"/>
            <geom name="torso_box" size="0.14 0.18 0.22" pos="-0.08 0 0.2" type="box" contype="2" rgba="0.9 0.9 0.92 1" mass="0"/>
            <site name="torso_imu" size="0.01" pos="-0.0955 0 0.2431"/>
            <body name="leftShoulderPitchLink" pos="-0.0316 0 0.2984">
              <inertial pos="-0.012 0.251 0" quat="0.5 0.5 -0.5 0.5" mass="2.65" diaginertia="0.01481 0.01372 0.0105"/>
              <joint name="leftShoulderPitch" range="-2.85 2" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="5.89"/>
              <geom name="left_shoulder" size="0.05 0.12495" pos="0 0.12495 0" quat="0.707107 0.707107 0 0" type="capsule" contype="2" rgba="0.75 0.75 0.78 1" mass="0"/>
              <body name="leftShoulderRollLink" pos="0 0.2499 0">
                <inertial pos="-0.0085 0.0207 -0.0011" quat="0.514551 0.477729 -0.525228 0.480778" mass="3.97" diaginertia="0.0168511 0.0146539 0.00639696"/>
                <joint name="leftShoulderRoll" range="-1.519 1.266" armature="0.05" damping="0.1" axis="1 0 0" limited="true" user="5.89"/>
                <body name="leftShoulderYawLink">
                  <inertial pos="-0.0043 0.2098 0.0073" quat="0.404818 0.251951 -0.635864 0.606894" mass="3.085" diaginertia="0.0429484 0.0401478 0.00304978"/>
                  <joint name="leftShoulderYaw" range="-3.1 2.18" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="11.5"/>
                  <geom name="left_upper_arm" size="0.05 0.165488" pos="0.0127 0.165 0" quat="0.707107 0.705021 -0.0542653 0" type="capsule" contype="2" rgba="0.75 0.75 0.78 1" mass="0"/>
                  <body name="leftElbowPitchLink" pos="0.0254 0.33 0">
                    <inertial pos="-0.01 0.13 0.0196" quat="0.767725 0.554404 0.260521 -0.188049" mass="6.03" diaginertia="0.0123178 0.0115202 0.00436396"/>
                    <joint name="leftElbowPitch" range="-2.174 0.12" armature="0.05" damping="0.1" limited="true" user="11.5"/>
                    <geom name="left_forearm" size="0.045 0.185607" pos="-0.015 0.185 0" quat="0.707107 0.704794 0.0571454 0" type="capsule" contype="2" friction="2" rgba="0.75 0.75 0.78 1" mass="0"/>
                    <geom name="left_palm" size="0.05" pos="-0.03 0.37 0" contype="2" friction="2" rgba="0.2 0.2 0.22 1" mass="0"/>
                    <site name="left_hand" size="0.01" pos="-0.03 0.37 0"/>
                  </body>
                </body>
              </body>
            </body>
            <body name="rightShoulderPitchLink" pos="-0.0316 0 0.2984">
              <inertial pos="0.012 -0.251 0" quat="0.5 0.5 -0.5 0.5" mass="2.65" diaginertia="0.01481 0.01372 0.0105"/>
              <joint name="rightShoulderPitch" range="-2.85 2" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="5.89"/>
              <geom name="right_shoulder" size="0.05 0.12495" pos="0 -0.12495 0" quat="0.707107 -0.707107 0 0" type="capsule" contype="2" rgba="0.75 0.75 0.78 1" mass="0"/>
              <body name="rightShoulderRollLink" pos="0 -0.2499 0">
                <inertial pos="0.0085 -0.0207 -0.0011" quat="0.525228 0.480778 -0.514551 0.477729" mass="3.97" diaginertia="0.0168511 0.0146539 0.00639696"/>
                <joint name="rightShoulderRoll" range="-1.266 1.519" armature="0.05" damping="0.1" axis="1 0 0" limited="true" user="5.89"/>
                <body name="rightShoulderYawLink">
                  <inertial pos="-0.0043 -0.2098 -0.0073" quat="0.466154 0.602965 -0.415493 0.496488" mass="3.085" diaginertia="0.0421091 0.0410305 0.00300644"/>
                  <joint name="rightShoulderYaw" range="-3.1 2.18" armature="0.05" damping="0.1" axis="0 1 0" limited="true" user="11.5"/>
                  <geom name="right_upper_arm" size="0.05 0.165488" pos="0.0127 -0.165 0" quat="0.707107 -0.705021 -0.0542653 0" type="capsule" contype="2" rgba="0.75 0.75 0.78 1" mass="0"/>
                  <body name="rightElbowPitchLink" pos="0.0254 -0.33 0">
                    <inertial pos="-0.01 -0.13 0.0196" quat="0.554404 0.767725 0.188049 -0.260521" mass="6.03" diaginertia="0.0123178 0.0115202 0.00436396"/>
                    <joint name="rightElbowPitch" range="-0.12 2.174" armature="0.05" damping="0.1" limited="true" user="11.5"/>
                    <geom name="right_forearm" size="0.045 0.185607" pos="-0.015 -0.185 0" quat="0.707107 -0.704794 0.0571454 0" type="capsule" contype="2" friction="2" rgba="0.75 0.75 0.78 1" mass="0"/>
                    <geom name="right_palm" size="0.05" pos="-0.03 -0.37 0" contype="2" friction="2" rgba="0.2 0.2 0.22 1" mass="0"/>
                    <site name="right_hand" size="0.01" pos="-0.03 -0.37 0"/>
                  </body>
                </body>
              </body>
            </body>
            <body name="lowerNeckPitchLink" pos="0.0204 0 0.3385">
              <inertial pos="-0.02 0 0.04" quat="0.77691 -0.0790784 -0.272933 0.561842" mass="1.05" diaginertia="0.0019107 0.00185249 0.000391906"/>
              <geom name="neck" size="0.045 0.140356" pos="0.03585 0 0.1357" quat="0.128784 0 -0.991673 0" type="capsule" contype="2" rgba="0.3 0.3 0.33 1" mass="0"/>
              <body name="neckYawLink" pos="-0.0519 0 0">
                <inertial pos="-0.03 -0.01 0.15" quat="0.173513 0.706848 0.579524 0.366623" mass="1.4" diaginertia="0.00299129 0.00276866 0.00127806"/>
                <body name="upperNeckPitchLink" pos="-0.06 0 0.196">
                  <inertial pos="0.1009 0.0058 0.0348" quat="0.937299 -0.130512 0.242193 -0.213962" mass="3.89" diaginertia="0.0415504 0.04155 0.0350096"/>
                  <body name="head" pos="0.1836 0 0.0754">
                    <inertial pos="-0.0755 0 0.0277" quat="0.945507 -0.00079776 0.325599 -0.000519145" mass="1.42" diaginertia="0.00466671 0.004118 0.00282629"/>
                    <geom name="head_box" size="0.0655 0.06 0.0295" pos="-0.05 0 -0.002" type="box" contype="2" rgba="0.2 0.2 0.22 1" mass="0"/>
                    <geom name="head_top_box" size="0.0235 0.06 0.059" pos="-0.093 0 0.087" type="box" contype="2" rgba="0.2 0.2 0.22 1" mass="0"/>
                    <body name="hokuyo_link">
                      <inertial pos="0.0324 0.0004 -0.0042" quat="0.00204641 0.903446 0.000635719 0.428696" mass="0.058" diaginertia="5.06674e-05 4.24101e-05 2.81725e-05"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="leftHipYaw" joint="leftHipYaw" ctrlrange="-190 190" ctrllimited="true"/>
    <general name="leftHipRoll" joint="leftHipRoll" ctrlrange="-350 350" ctrllimited="true"/>
    <general name="leftHipPitch" joint="leftHipPitch" ctrlrange="-350 350" ctrllimited="true"/>
    <general name="leftKneePitch" joint="leftKneePitch" ctrlrange="-350 350" ctrllimited="true"/>
    <general name="leftAnklePitch" joint="leftAnklePitch" ctrlrange="-205 205" ctrllimited="true"/>
    <general name="leftAnkleRoll" joint="leftAnkleRoll" ctrlrange="-205 205" ctrllimited="true"/>
    <general name="rightHipYaw" joint="rightHipYaw" ctrlrange="-190 190" ctrllimited="true"/>
    <general name="rightHipRoll" joint="rightHipRoll" ctrlrange="-350 350" ctrllimited="true"/>
    <general name="rightHipPitch" joint="rightHipPitch" ctrlrange="-350 350" ctrllimited="true"/>
    <general name="rightKneePitch" joint="rightKneePitch" ctrlrange="-350 350" ctrllimited="true"/>
    <general name="rightAnklePitch" joint="rightAnklePitch" ctrlrange="-205 205" ctrllimited="true"/>
    <general name="rightAnkleRoll" joint="rightAnkleRoll" ctrlrange="-205 205" ctrllimited="true"/>
    <general name="torsoYaw" joint="torsoYaw" ctrlrange="-190 190" ctrllimited="true"/>
    <general name="torsoPitch" joint="torsoPitch" ctrlrange="-150 150" ctrllimited="true"/>
    <general name="torsoRoll" joint="torsoRoll" ctrlrange="-150 150" ctrllimited="true"/>
    <general name="leftShoulderPitch" joint="leftShoulderPitch" ctrlrange="-190 190" ctrllimited="true"/>
    <general name="leftShoulderRoll" joint="leftShoulderRoll" ctrlrange="-190 190" ctrllimited="true"/>
    <general name="leftShoulderYaw" joint="leftShoulderYaw" ctrlrange="-65 65" ctrllimited="true"/>
    <general name="leftElbowPitch" joint="leftElbowPitch" ctrlrange="-65 65" ctrllimited="true"/>
    <general name="rightShoulderPitch" joint="rightShoulderPitch" ctrlrange="-190 190" ctrllimited="true"/>
    <general name="rightShoulderRoll" joint="rightShoulderRoll" ctrlrange="-190 190" ctrllimited="true"/>
    <general name="rightShoulderYaw" joint="rightShoulderYaw" ctrlrange="-65 65" ctrllimited="true"/>
    <general name="rightElbowPitch" joint="rightElbowPitch" ctrlrange="-65 65" ctrllimited="true"/>
  </actuator>

  <sensor>
    <jointpos joint="leftHipYaw" name="q:leftHipYaw"/>
    <jointpos joint="leftHipRoll" name="q:leftHipRoll"/>
    <jointpos joint="leftHipPitch" name="q:leftHipPitch"/>
    <jointpos joint="leftKneePitch" name="q:leftKneePitch"/>
    <jointpos joint="leftAnklePitch" name="q:leftAnklePitch"/>
    <jointpos joint="leftAnkleRoll" name="q:leftAnkleRoll"/>
    <jointpos joint="rightHipYaw" name="q:rightHipYaw"/>
    <jointpos joint="rightHipRoll" name="q:rightHipRoll"/>
    <jointpos joint="rightHipPitch" name="q:rightHipPitch"/>
    <jointpos joint="rightKneePitch" name="q:rightKneePitch"/>
    <jointpos joint="rightAnklePitch" name="q:rightAnklePitch"/>
    <jointpos joint="rightAnkleRoll" name="q:rightAnkleRoll"/>
    <jointpos joint="torsoYaw" name="q:torsoYaw"/>
    <jointpos joint="torsoPitch" name="q:torsoPitch"/>
    <jointpos joint="torsoRoll" name="q:torsoRoll"/>
    <jointpos joint="leftShoulderPitch" name="q:leftShoulderPitch"/>
    <jointpos joint="leftShoulderRoll" name="q:leftShoulderRoll"/>
    <jointpos joint="leftShoulderYaw" name="q:leftShoulderYaw"/>
    <jointpos joint="leftElbowPitch" name="q:leftElbowPitch"/>
    <jointpos joint="rightShoulderPitch" name="q:rightShoulderPitch"/>
    <jointpos joint="rightShoulderRoll" name="q:rightShoulderRoll"/>
    <jointpos joint="rightShoulderYaw" name="q:rightShoulderYaw"/>
    <jointpos joint="rightElbowPitch" name="q:rightElbowPitch"/>
    <jointvel joint="leftHipYaw" name="dq:leftHipYaw"/>
    <jointvel joint="leftHipRoll" name="dq:leftHipRoll"/>
    <jointvel joint="leftHipPitch" name="dq:leftHipPitch"/>
    <jointvel joint="leftKneePitch" name="dq:leftKneePitch"/>
    <jointvel joint="leftAnklePitch" name="dq:leftAnklePitch"/>
    <jointvel joint="leftAnkleRoll" name="dq:leftAnkleRoll"/>
    <jointvel joint="rightHipYaw" name="dq:rightHipYaw"/>
    <jointvel joint="rightHipRoll" name="dq:rightHipRoll"/>
    <jointvel joint="rightHipPitch" name="dq:rightHipPitch"/>
    <jointvel joint="rightKneePitch" name="dq:rightKneePitch"/>
    <jointvel joint="rightAnklePitch" name="dq:rightAnklePitch"/>
    <jointvel joint="rightAnkleRoll" name="dq:rightAnkleRoll"/>
    <jointvel joint="torsoYaw" name="dq:torsoYaw"/>
    <jointvel joint="torsoPitch" name="dq:torsoPitch"/>
    <jointvel joint="torsoRoll" name="dq:torsoRoll"/>
    <jointvel joint="leftShoulderPitch" name="dq:leftShoulderPitch"/>
    <jointvel joint="leftShoulderRoll" name="dq:leftShoulderRoll"/>
    <jointvel joint="leftShoulderYaw" name="dq:leftShoulderYaw"/>
    <jointvel joint="leftElbowPitch" name="dq:leftElbowPitch"/>
    <jointvel joint="rightShoulderPitch" name="dq:rightShoulderPitch"/>
    <jointvel joint="rightShoulderRoll" name="dq:rightShoulderRoll"/>
    <jointvel joint="rightShoulderYaw" name="dq:rightShoulderYaw"/>
    <jointvel joint="rightElbowPitch" name="dq:rightElbowPitch"/>
    <framequat objtype="site" objname="pelvis_imu" name="pelvis_imu:orientation"/>
    <gyro site="pelvis_imu" name="pelvis_imu:gyro"/>
    <accelerometer site="pelvis_imu" name="pelvis_imu:accelerometer"/>
    <framequat objtype="site" objname="torso_imu" name="torso_imu:orientation"/>
    <gyro site="torso_imu" name="torso_imu:gyro"/>
    <accelerometer site="torso_imu" name="torso_imu:accelerometer"/>
    <force site="left_foot_ft" name="left_foot_ft:force"/>
    <torque site="left_foot_ft" name="left_foot_ft:torque"/>
    <framepos objtype="site" objname="left_hand" name="left_hand:position"/>
    <force site="right_foot_ft" name="right_foot_ft:force"/>
    <torque site="right_foot_ft" name="right_foot_ft:torque"/>
    <framepos objtype="site" objname="right_hand" name="right_hand:position"/>
  </sensor>
</mujoco>
