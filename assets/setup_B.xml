<mujoco model="mjlumen">
  <compiler angle="radian"/>

  <option timestep="0.005" gravity="0 0 0" integrator="implicitfast" jacobian="dense">
    <flag midphase="disable" island="disable"/>
  </option>

  <visual>
    <global fovy="30" offwidth="1280" offheight="1280"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.55 0.55 0.55" diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
  </visual>

  <default>
    <default class="robot">
      <joint limited="true"/>
      <geom type="capsule" contype="2" condim="1" group="2" priority="1" material="robot"/>
      <site size="0.0005 0.005 0.005" group="4" rgba="1 1 1 0"/>
    </default>
    <default class="wall">
      <geom type="capsule" conaffinity="2" condim="1" group="1" material="tissue"/>
    </default>
    <default class="sheath">
      <geom type="capsule" conaffinity="2" condim="1" group="3" material="sheath"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0"/>
    </default>
  </default>

  <asset>
    <texture type="skybox" colorspace="auto" name="skybox" builtin="flat" rgb1="0.12 0.12 0.14" rgb2="0.12 0.12 0.14" width="16" height="96"/>
    <material name="tissue" specular="0.1" rgba="0.85 0.45 0.45 1"/>
    <material name="sheath" rgba="0.55 0.55 0.6 1"/>
    <material name="robot" specular="0.3" rgba="0.2 0.6 0.95 1"/>
    <material name="robot_tip" specular="0.3" rgba="0.95 0.8 0.2 1"/>
    <material name="goal" rgba="0.2 0.9 0.3 0.8"/>
    <material name="floor" rgba="0.13 0.13 0.15 1"/>
  </asset>

  <worldbody>
    <geom name="floor" class="visual" size="1 1 0.01" pos="0 0 -0.004" type="plane" material="floor"/>
    <site name="goal" class="visual" size="0.00200536" pos="0.064527 -0.0059215 0" material="goal"/>
    <camera name="top" projection="orthographic" pos="0.0366288 0.00545277 1" fovy="0.115649"/>
    <camera name="oblique" quat="0.956286 0.292434 0 0" pos="0.0366288 -0.0847531 0.120274"/>
    <light name="top" castshadow="false" pos="0 0 1" diffuse="0.3 0.3 0.3" type="directional"/>
    <body name="carriage" pos="-0.09 0 0">
      <joint name="insertion" type="slide" range="0 0.09" armature="0.001" damping="0.5" axis="1 0 0" limited="true"/>
      <geom name="carriage_marker" class="visual" size="0.001" mass="1e-05" material="sheath"/>
      <body name="link_0">
        <joint name="hinge_0" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
        <geom name="link_0_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.971541 0.971541"/>
        <body name="link_1" pos="0.005 0 0">
          <joint name="hinge_1" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
          <geom name="link_1_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.971903 0.971903"/>
          <body name="link_2" pos="0.005 0 0">
            <joint name="hinge_2" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
            <geom name="link_2_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.972779 0.972779"/>
            <body name="link_3" pos="0.005 0 0">
              <joint name="hinge_3" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
              <geom name="link_3_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.97422 0.97422"/>
              <body name="link_4" pos="0.005 0 0">
                <joint name="hinge_4" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                <geom name="link_4_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.976142 0.976142"/>
                <body name="link_5" pos="0.005 0 0">
                  <joint name="hinge_5" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                  <geom name="link_5_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.97838 0.97838"/>
                  <body name="link_6" pos="0.005 0 0">
                    <joint name="hinge_6" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                    <geom name="link_6_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.980752 0.980752"/>
                    <body name="link_7" pos="0.005 0 0">
                      <joint name="hinge_7" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                      <geom name="link_7_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.983101 0.983101"/>
                      <body name="link_8" pos="0.005 0 0">
                        <joint name="hinge_8" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                        <geom name="link_8_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.985317 0.985317"/>
                        <body name="link_9" pos="0.005 0 0">
                          <joint name="hinge_9" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                          <geom name="link_9_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.987339 0.987339"/>
                          <body name="link_10" pos="0.005 0 0">
                            <joint name="hinge_10" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                            <geom name="link_10_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.989141 0.989141"/>
                            <body name="link_11" pos="0.005 0 0">
                              <joint name="hinge_11" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                              <geom name="link_11_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.99072 0.99072"/>
                              <body name="link_12" pos="0.005 0 0">
                                <joint name="hinge_12" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                <geom name="link_12_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.992087 0.992087"/>
                                <body name="link_13" pos="0.005 0 0">
                                  <joint name="hinge_13" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                  <geom name="link_13_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.99326 0.99326"/>
                                  <body name="link_14" pos="0.005 0 0">
                                    <joint name="hinge_14" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                    <geom name="link_14_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.99426 0.99426"/>
                                    <body name="link_15" pos="0.005 0 0">
                                      <joint name="hinge_15" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                      <geom name="link_15_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.995109 0.995109"/>
                                      <body name="link_16" pos="0.005 0 0">
                                        <joint name="hinge_16" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                        <geom name="link_16_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.995826 0.995826"/>
                                        <body name="link_17" pos="0.005 0 0">
                                          <joint name="hinge_17" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                          <geom name="link_17_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.99643 0.99643" material="robot_tip"/>
                                          <site name="tip" class="robot" pos="0.005 0 0"/>
                                        </body>
                                      </body>
                                    </body>
                                  </body>
                                </body>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="wall_trunk_right">
      <geom name="wall_trunk_right_0" class="wall" size="0.002 0.0035795" pos="0.00361503 -0.00766463 0" quat="0.707107 0.0127681 -0.706991 0"/>
      <geom name="wall_trunk_right_1" class="wall" size="0.002 0.0035795" pos="0.0108404 -0.00740357 0" quat="0.707107 0.0382877 -0.706069 0"/>
      <geom name="wall_trunk_right_2" class="wall" size="0.002 0.0035795" pos="0.0180516 -0.00688179 0" quat="0.707107 0.0637574 -0.704227 0"/>
      <geom name="wall_trunk_right_3" class="wall" size="0.002 0.0035795" pos="0.0252392 -0.00609997 0" quat="0.707107 0.0891439 -0.701465 0"/>
      <geom name="wall_trunk_right_4" class="wall" size="0.002 0.00329968" pos="0.0321178 -0.0051044 0" quat="0.707107 0.114414 -0.697789 0"/>
    </body>
    <body name="wall_trunk_left">
      <geom name="wall_trunk_left_0" class="wall" size="0.002 0.00351404" pos="0.00347578 0.00779535 0" quat="0.707107 0.0133037 -0.706982 0"/>
      <geom name="wall_trunk_left_1" class="wall" size="0.002 0.00351404" pos="0.0104224 0.00805689 0" quat="0.707107 0.0398921 -0.705981 0"/>
      <geom name="wall_trunk_left_2" class="wall" size="0.002 0.00351404" pos="0.0173543 0.00857958 0" quat="0.707107 0.0664241 -0.70398 0"/>
      <geom name="wall_trunk_left_3" class="wall" size="0.002 0.00351404" pos="0.0242616 0.00936269 0" quat="0.707107 0.0928621 -0.700983 0"/>
      <geom name="wall_trunk_left_4" class="wall" size="0.002 0.00351404" pos="0.0311346 0.0104051 0" quat="0.707107 0.119169 -0.696993 0"/>
    </body>
    <body name="wall_main_outer">
      <geom name="wall_main_outer_0" class="wall" size="0.002 0.00425288" pos="0.0386753 0.011872 0" quat="0.707107 0.148043 -0.691436 0"/>
      <geom name="wall_main_outer_1" class="wall" size="0.002 0.00425288" pos="0.0468592 0.0138201 0" quat="0.707107 0.17937 -0.683978 0"/>
      <geom name="wall_main_outer_2" class="wall" size="0.002 0.00425288" pos="0.0549458 0.0161388 0" quat="0.707107 0.210324 -0.675103 0"/>
      <geom name="wall_main_outer_3" class="wall" size="0.002 0.00425288" pos="0.0629185 0.0188233 0" quat="0.707107 0.240842 -0.664827 0"/>
      <geom name="wall_main_outer_4" class="wall" size="0.002 0.00425288" pos="0.0707606 0.021868 0" quat="0.707107 0.270861 -0.653173 0"/>
      <geom name="wall_main_outer_5" class="wall" size="0.002 0.00425288" pos="0.0784561 0.0252665 0" quat="0.707107 0.300318 -0.640164 0"/>
    </body>
    <body name="wall_main_inner">
      <geom name="wall_main_inner_1" class="wall" size="0.000251684 0.000491636" pos="0.056806 0.00234984 0" quat="0.707107 0.212447 -0.674438 0"/>
      <geom name="wall_main_inner_2" class="wall" size="0.000503367 0.000491636" pos="0.0578194 0.0024052 0" quat="0.707107 0.212447 -0.674438 0"/>
      <geom name="wall_main_inner_3" class="wall" size="0.000755051 0.000491636" pos="0.0588329 0.00246057 0" quat="0.707107 0.212447 -0.674438 0"/>
      <geom name="wall_main_inner_4" class="wall" size="0.00100673 0.000491636" pos="0.0598464 0.00251593 0" quat="0.707107 0.212447 -0.674438 0"/>
      <geom name="wall_main_inner_5" class="wall" size="0.00125842 0.000491636" pos="0.0608598 0.0025713 0" quat="0.707107 0.212447 -0.674438 0"/>
      <geom name="wall_main_inner_6" class="wall" size="0.0015101 0.000491636" pos="0.0618733 0.00262666 0" quat="0.707107 0.212447 -0.674438 0"/>
      <geom name="wall_main_inner_7" class="wall" size="0.00176178 0.000491636" pos="0.0628868 0.00268203 0" quat="0.707107 0.212447 -0.674438 0"/>
      <geom name="wall_main_inner_8" class="wall" size="0.002 0.000491636" pos="0.0638962 0.00275024 0" quat="0.707107 0.212447 -0.674438 0"/>
      <geom name="wall_main_inner_9" class="wall" size="0.002 0.000214577" pos="0.0646512 0.0030002 0" quat="0.707107 0.242336 -0.664284 0"/>
      <geom name="wall_main_inner_10" class="wall" size="0.002 0.00421015" pos="0.068808 0.00451662 0" quat="0.707107 0.242336 -0.664284 0"/>
      <geom name="wall_main_inner_11" class="wall" size="0.002 0.00442473" pos="0.0769313 0.00769239 0" quat="0.707107 0.271741 -0.652807 0"/>
      <geom name="wall_main_inner_12" class="wall" size="0.002 0.00442473" pos="0.0851028 0.01131 0" quat="0.707107 0.300605 -0.640028 0"/>
    </body>
    <body name="wall_branch_outer">
      <geom name="wall_branch_outer_0" class="wall" size="0.002 0.00347962" pos="0.0386013 -0.00587136 0" quat="0.707107 -0.264354 -0.655833 0"/>
      <geom name="wall_branch_outer_1" class="wall" size="0.002 0.00375944" pos="0.04548 -0.00843206 0" quat="0.707107 -0.230171 -0.668597 0"/>
      <geom name="wall_branch_outer_2" class="wall" size="0.002 0.00375944" pos="0.0527462 -0.0107256 0" quat="0.707107 -0.195375 -0.67958 0"/>
      <geom name="wall_branch_outer_3" class="wall" size="0.002 0.00375944" pos="0.0601211 -0.0126413 0" quat="0.707107 -0.160058 -0.688753 0"/>
      <geom name="wall_branch_outer_4" class="wall" size="0.002 0.00375944" pos="0.0675849 -0.0141739 0" quat="0.707107 -0.124316 -0.696093 0"/>
      <geom name="wall_branch_outer_5" class="wall" size="0.002 0.00375944" pos="0.0751179 -0.0153196 0" quat="0.707107 -0.0882424 -0.701579 0"/>
      <geom name="wall_branch_outer_6" class="wall" size="0.002 0.00375944" pos="0.0826999 -0.0160751 0" quat="0.707107 -0.051934 -0.705197 0"/>
    </body>
    <body name="wall_branch_inner">
      <geom name="wall_branch_inner_1" class="wall" size="0.000236446 0.000461872" pos="0.0567229 0.00201354 0" quat="0.707107 -0.184474 -0.682619 0"/>
      <geom name="wall_branch_inner_2" class="wall" size="0.000472892 0.000461872" pos="0.0576764 0.0020008 0" quat="0.707107 -0.184474 -0.682619 0"/>
      <geom name="wall_branch_inner_3" class="wall" size="0.000709339 0.000461872" pos="0.0586298 0.00198807 0" quat="0.707107 -0.184474 -0.682619 0"/>
      <geom name="wall_branch_inner_4" class="wall" size="0.000945785 0.000461872" pos="0.0595832 0.00197533 0" quat="0.707107 -0.184474 -0.682619 0"/>
      <geom name="wall_branch_inner_5" class="wall" size="0.00118223 0.000461872" pos="0.0605367 0.0019626 0" quat="0.707107 -0.184474 -0.682619 0"/>
      <geom name="wall_branch_inner_6" class="wall" size="0.00141868 0.000461872" pos="0.0614901 0.00194986 0" quat="0.707107 -0.184474 -0.682619 0"/>
      <geom name="wall_branch_inner_7" class="wall" size="0.00165512 0.000468733" pos="0.0623783 0.00197611 0" quat="0.707107 -0.151473 -0.690692 0"/>
      <geom name="wall_branch_inner_8" class="wall" size="0.00187679 0.000468733" pos="0.0633415 0.00199181 0" quat="0.707107 -0.151473 -0.690692 0"/>
      <geom name="wall_branch_inner_9" class="wall" size="0.002 0.000468733" pos="0.0642836 0.00191134 0" quat="0.707107 -0.151473 -0.690692 0"/>
      <geom name="wall_branch_inner_10" class="wall" size="0.002 0.0018269" pos="0.0665259 0.00141958 0" quat="0.707107 -0.151473 -0.690692 0"/>
      <geom name="wall_branch_inner_11" class="wall" size="0.002 0.0032331" pos="0.0714038 0.000506466 0" quat="0.707107 -0.118122 -0.697171 0"/>
      <geom name="wall_branch_inner_12" class="wall" size="0.002 0.0032331" pos="0.0777063 -0.000406206 0" quat="0.707107 -0.0844986 -0.70204 0"/>
      <geom name="wall_branch_inner_13" class="wall" size="0.002 0.0032331" pos="0.0840453 -0.00101509 0" quat="0.707107 -0.0506799 -0.705288 0"/>
    </body>
    <body name="wall_main_cap">
      <geom name="wall_main_cap_0" class="wall" size="0.002 0.0057296" pos="0.0874975 0.0210221 0" quat="0.707107 -0.633159 -0.314816 0"/>
    </body>
    <body name="wall_branch_cap">
      <geom name="wall_branch_cap_0" class="wall" size="0.002 0.00556378" pos="0.0888592 -0.00889451 0" quat="0.707107 0.706302 -0.0337218 0"/>
    </body>
    <body name="wall_carina_tip">
      <geom name="wall_carina_tip" class="wall" size="0.0003" pos="0.056392 0.00216879 0" type="sphere"/>
    </body>
    <body name="sheath">
      <geom name="sheath_left" class="sheath" size="0.002 0.049" pos="-0.051 0.00325 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="entry_left" class="sheath" size="0.002 0.0022398" pos="-0.002 0.0054898 0" quat="0.707107 0.707107 0 0"/>
      <geom name="sheath_right" class="sheath" size="0.002 0.049" pos="-0.051 -0.00325 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="entry_right" class="sheath" size="0.002 0.0022398" pos="-0.002 -0.0054898 0" quat="0.707107 -0.707107 0 0"/>
    </body>
  </worldbody>

  <tendon>
    <fixed name="bend" springlength="0">
      <joint joint="hinge_15" coef="1"/>
      <joint joint="hinge_16" coef="1"/>
      <joint joint="hinge_17" coef="1"/>
    </fixed>
  </tendon>

  <actuator>
    <general name="insert" joint="insertion" ctrlrange="0 0.09" ctrllimited="true" forcelimited="true" forcerange="-0.1 0.1" input="pos" biastype="affine" gainprm="100" biasprm="0 -100"/>
    <general name="bend" tendon="bend" ctrlrange="-1.5708 1.5708" ctrllimited="true" forcelimited="true" forcerange="-0.0115192 0.0115192" input="pos" biastype="affine" gainprm="0.0266667" biasprm="0 -0.02"/>
  </actuator>
</mujoco>
