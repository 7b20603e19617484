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
    <site name="goal" class="visual" size="0.0017767" pos="0.0594943 0.00869878 0" material="goal"/>
    <camera name="top" projection="orthographic" pos="0.0328479 0.017945 1" fovy="0.107179"/>
    <camera name="oblique" quat="0.956286 0.292434 0 0" pos="0.0328479 -0.0656549 0.111467"/>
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
      <geom name="wall_trunk_right_0" class="wall" size="0.002 0.00269643" pos="0.00275936 -0.00698853 0" quat="0.707107 0.0227411 -0.706741 0"/>
      <geom name="wall_trunk_right_1" class="wall" size="0.002 0.00269643" pos="0.00826665 -0.00663374 0" quat="0.707107 0.0681293 -0.703817 0"/>
      <geom name="wall_trunk_right_2" class="wall" size="0.002 0.00269643" pos="0.0137397 -0.00592563 0" quat="0.707107 0.113236 -0.697981 0"/>
      <geom name="wall_trunk_right_3" class="wall" size="0.002 0.00269643" pos="0.019156 -0.00486713 0" quat="0.707107 0.157873 -0.689258 0"/>
      <geom name="wall_trunk_right_4" class="wall" size="0.002 0.00269643" pos="0.024493 -0.00346262 0" quat="0.707107 0.201858 -0.677682 0"/>
      <geom name="wall_trunk_right_5" class="wall" size="0.002 0.00269643" pos="0.0297287 -0.00171791 0" quat="0.707107 0.245007 -0.663303 0"/>
      <geom name="wall_trunk_right_6" class="wall" size="0.002 0.00244059" pos="0.0346075 0.000255901 0" quat="0.707107 0.287143 -0.64618 0"/>
    </body>
    <body name="wall_trunk_left">
      <geom name="wall_trunk_left_0" class="wall" size="0.002 0.00238982" pos="0.0023237 0.00715274 0" quat="0.707107 0.0229321 -0.706735 0"/>
      <geom name="wall_trunk_left_1" class="wall" size="0.002 0.00238982" pos="0.00696133 0.00745402 0" quat="0.707107 0.0686999 -0.703762 0"/>
      <geom name="wall_trunk_left_2" class="wall" size="0.002 0.00238982" pos="0.0115697 0.00805531 0" quat="0.707107 0.114179 -0.697828 0"/>
      <geom name="wall_trunk_left_3" class="wall" size="0.002 0.00238982" pos="0.0161293 0.00895409 0" quat="0.707107 0.159177 -0.688958 0"/>
      <geom name="wall_trunk_left_4" class="wall" size="0.002 0.00238982" pos="0.0206212 0.0101466 0" quat="0.707107 0.203506 -0.677189 0"/>
      <geom name="wall_trunk_left_5" class="wall" size="0.002 0.00238982" pos="0.0250262 0.0116277 0" quat="0.707107 0.246978 -0.662572 0"/>
      <geom name="wall_trunk_left_6" class="wall" size="0.002 0.00238982" pos="0.029326 0.0133914 0" quat="0.707107 0.289412 -0.645167 0"/>
    </body>
    <body name="wall_main_outer">
      <geom name="wall_main_outer_0" class="wall" size="0.002 0.00266172" pos="0.0337316 0.0155624 0" quat="0.707107 0.332933 -0.623823 0"/>
      <geom name="wall_main_outer_1" class="wall" size="0.002 0.00266172" pos="0.0382065 0.0181625 0" quat="0.707107 0.377101 -0.598159 0"/>
      <geom name="wall_main_outer_2" class="wall" size="0.002 0.00266172" pos="0.042482 0.021079 0" quat="0.707107 0.419301 -0.569374 0"/>
      <geom name="wall_main_outer_3" class="wall" size="0.002 0.00266172" pos="0.0465358 0.0242964 0" quat="0.707107 0.459312 -0.537617 0"/>
      <geom name="wall_main_outer_4" class="wall" size="0.002 0.00266172" pos="0.0503468 0.0277982 0" quat="0.707107 0.496927 -0.503054 0"/>
      <geom name="wall_main_outer_5" class="wall" size="0.002 0.00266172" pos="0.053895 0.031566 0" quat="0.707107 0.531948 -0.465866 0"/>
      <geom name="wall_main_outer_6" class="wall" size="0.002 0.00266172" pos="0.0571619 0.03558 0" quat="0.707107 0.564193 -0.426247 0"/>
      <geom name="wall_main_outer_7" class="wall" size="0.002 0.00266172" pos="0.0601305 0.0398195 0" quat="0.707107 0.593493 -0.384403 0"/>
    </body>
    <body name="wall_main_inner">
      <geom name="wall_main_inner_1" class="wall" size="0.000226866 0.000450209" pos="0.0516326 0.0124621 0" quat="0.707107 0.443362 -0.550845 0"/>
      <geom name="wall_main_inner_2" class="wall" size="0.000453732 0.000450209" pos="0.0524762 0.01285 0" quat="0.707107 0.443362 -0.550845 0"/>
      <geom name="wall_main_inner_3" class="wall" size="0.000680598 0.000450209" pos="0.0533199 0.0132378 0" quat="0.707107 0.443362 -0.550845 0"/>
      <geom name="wall_main_inner_4" class="wall" size="0.000907464 0.000450209" pos="0.0541636 0.0136257 0" quat="0.707107 0.443362 -0.550845 0"/>
      <geom name="wall_main_inner_5" class="wall" size="0.00113433 0.000450209" pos="0.0550073 0.0140135 0" quat="0.707107 0.443362 -0.550845 0"/>
      <geom name="wall_main_inner_6" class="wall" size="0.00135712 0.000402373" pos="0.0558606 0.0144512 0" quat="0.707107 0.477918 -0.521147 0"/>
      <geom name="wall_main_inner_7" class="wall" size="0.00155783 0.000402373" pos="0.0565894 0.0148472 0" quat="0.707107 0.477918 -0.521147 0"/>
      <geom name="wall_main_inner_8" class="wall" size="0.00175855 0.000402373" pos="0.0573181 0.0152431 0" quat="0.707107 0.477918 -0.521147 0"/>
      <geom name="wall_main_inner_9" class="wall" size="0.00195926 0.000402373" pos="0.0580469 0.0156391 0" quat="0.707107 0.477918 -0.521147 0"/>
      <geom name="wall_main_inner_10" class="wall" size="0.002 0.000402373" pos="0.0586675 0.016153 0" quat="0.707107 0.477918 -0.521147 0"/>
      <geom name="wall_main_inner_11" class="wall" size="0.002 0.000689388" pos="0.0594722 0.0168909 0" quat="0.707107 0.477918 -0.521147 0"/>
      <geom name="wall_main_inner_12" class="wall" size="0.002 0.00270125" pos="0.0619415 0.0193971 0" quat="0.707107 0.510489 -0.489286 0"/>
      <geom name="wall_main_inner_13" class="wall" size="0.002 0.00270125" pos="0.0656365 0.0235096 0" quat="0.707107 0.540941 -0.455393 0"/>
      <geom name="wall_main_inner_14" class="wall" size="0.002 0.00270125" pos="0.0690589 0.0278515 0" quat="0.707107 0.569147 -0.419609 0"/>
      <geom name="wall_main_inner_15" class="wall" size="0.002 0.00270125" pos="0.0721946 0.0324048 0" quat="0.707107 0.59499 -0.382083 0"/>
    </body>
    <body name="wall_branch_outer">
      <geom name="wall_branch_outer_0" class="wall" size="0.002 0.0022881" pos="0.0391181 0.00105783 0" quat="0.707107 -0.0584554 -0.704686 0"/>
      <geom name="wall_branch_outer_1" class="wall" size="0.002 0.00254394" pos="0.0440809 0.000828198 0" quat="0.707107 -0.0093972 -0.707044 0"/>
      <geom name="wall_branch_outer_2" class="wall" size="0.002 0.00254394" pos="0.0493034 0.000940219 0" quat="0.707107 0.0397063 -0.705991 0"/>
      <geom name="wall_branch_outer_3" class="wall" size="0.002 0.00254394" pos="0.0545055 0.0014145 0" quat="0.707107 0.0886183 -0.701532 0"/>
      <geom name="wall_branch_outer_4" class="wall" size="0.002 0.00254394" pos="0.0596622 0.00224876 0" quat="0.707107 0.137103 -0.693688 0"/>
      <geom name="wall_branch_outer_5" class="wall" size="0.002 0.00254394" pos="0.0647485 0.00343896 0" quat="0.707107 0.184926 -0.682497 0"/>
      <geom name="wall_branch_outer_6" class="wall" size="0.002 0.00254394" pos="0.06974 0.00497937 0" quat="0.707107 0.231856 -0.668014 0"/>
      <geom name="wall_branch_outer_7" class="wall" size="0.002 0.00254394" pos="0.0746124 0.00686256 0" quat="0.707107 0.277669 -0.650308 0"/>
      <geom name="wall_branch_outer_8" class="wall" size="0.002 0.00254394" pos="0.0793424 0.00907943 0" quat="0.707107 0.322141 -0.629464 0"/>
    </body>
    <body name="wall_branch_inner">
      <geom name="wall_branch_inner_1" class="wall" size="0.00022978 0.000455992" pos="0.0517693 0.012182 0" quat="0.707107 0.0836629 -0.70214 0"/>
      <geom name="wall_branch_inner_2" class="wall" size="0.00045956 0.000455992" pos="0.0526477 0.0125181 0" quat="0.707107 0.0836629 -0.70214 0"/>
      <geom name="wall_branch_inner_3" class="wall" size="0.000689341 0.000455992" pos="0.0535261 0.0128542 0" quat="0.707107 0.0836629 -0.70214 0"/>
      <geom name="wall_branch_inner_4" class="wall" size="0.000919121 0.000455992" pos="0.0544045 0.0131902 0" quat="0.707107 0.0836629 -0.70214 0"/>
      <geom name="wall_branch_inner_5" class="wall" size="0.0011489 0.000455992" pos="0.0551977 0.0135457 0" quat="0.707107 0.133093 -0.694468 0"/>
      <geom name="wall_branch_inner_6" class="wall" size="0.00135214 0.000455992" pos="0.0560551 0.013917 0" quat="0.707107 0.133093 -0.694468 0"/>
      <geom name="wall_branch_inner_7" class="wall" size="0.00155578 0.000455992" pos="0.0569124 0.0142886 0" quat="0.707107 0.133093 -0.694468 0"/>
      <geom name="wall_branch_inner_8" class="wall" size="0.00178188 0.000455992" pos="0.0577656 0.0146824 0" quat="0.707107 0.133093 -0.694468 0"/>
      <geom name="wall_branch_inner_9" class="wall" size="0.002 0.000455992" pos="0.0586202 0.0150682 0" quat="0.707107 0.133093 -0.694468 0"/>
      <geom name="wall_branch_inner_10" class="wall" size="0.002 0.000153196" pos="0.0590782 0.0151619 0" quat="0.707107 0.181857 -0.683321 0"/>
      <geom name="wall_branch_inner_11" class="wall" size="0.002 0.00212676" pos="0.0612814 0.0157483 0" quat="0.707107 0.181857 -0.683321 0"/>
      <geom name="wall_branch_inner_12" class="wall" size="0.002 0.00227996" pos="0.0653576 0.0169947 0" quat="0.707107 0.229711 -0.668755 0"/>
      <geom name="wall_branch_inner_13" class="wall" size="0.002 0.00227996" pos="0.0694803 0.018576 0" quat="0.707107 0.276416 -0.650841 0"/>
      <geom name="wall_branch_inner_14" class="wall" size="0.002 0.00227996" pos="0.073481 0.0204448 0" quat="0.707107 0.321737 -0.629671 0"/>
    </body>
    <body name="wall_main_cap">
      <geom name="wall_main_cap_0" class="wall" size="0.002 0.00507629" pos="0.0686397 0.0400792 0" quat="0.707107 -0.362715 -0.606991 0"/>
    </body>
    <body name="wall_branch_cap">
      <geom name="wall_branch_cap_0" class="wall" size="0.002 0.00439579" pos="0.0803062 0.0168324 0" quat="0.707107 0.617897 0.343808 0"/>
    </body>
    <body name="wall_carina_tip">
      <geom name="wall_carina_tip" class="wall" size="0.0003" pos="0.0514404 0.0122135 0" type="sphere"/>
    </body>
    <body name="sheath">
      <geom name="sheath_left" class="sheath" size="0.002 0.049" pos="-0.051 0.00325 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="entry_left" class="sheath" size="0.002 0.00191314" pos="-0.002 0.00516314 0" quat="0.707107 0.707107 0 0"/>
      <geom name="sheath_right" class="sheath" size="0.002 0.049" pos="-0.051 -0.00325 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="entry_right" class="sheath" size="0.002 0.00191314" pos="-0.002 -0.00516314 0" quat="0.707107 -0.707107 0 0"/>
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
