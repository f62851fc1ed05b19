<?xml version="1.0" encoding="UTF-8"?>
<!-- The study's traffic. Roles come from <param key="role">: ego, follower, leader.
     departPos is the front bumper [m along the lane]. Start gaps (bumper to bumper):
     follower 7 m behind the ego, f1 10 m ahead of the ego, f2 10 m ahead of f1.
     A leader with brake.* parameters is scripted by the scenario controller; a leader
     without them (or with brake.scripted="false") is a plain SUMO car-follower.
     Cruise 2.1 m/s: the paper's code drove the vehicles ahead at 25 % of Town 2's
     30 km/h; the calibration (README) chose it over the SPEC's earlier 4 m/s. -->
<routes>
    <vType id="ego_car" length="4.8" width="1.85" minGap="0" accel="3.5" decel="8.0"
           emergencyDecel="8.0" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="follower_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="4.5" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="leader_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="9.0" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>

    <route id="ego_route" edges="ego_road"/>

    <vehicle id="b" type="follower_car" route="ego_route" depart="0" departLane="best"
             departPos="18.2" departSpeed="0">
        <param key="role" value="follower"/>
    </vehicle>
    <vehicle id="ego" type="ego_car" route="ego_route" depart="0" departLane="best"
             departPos="30.0" departSpeed="0">
        <param key="role" value="ego"/>
    </vehicle>
    <vehicle id="f1" type="leader_car" route="ego_route" depart="0" departLane="best"
             departPos="44.8" departSpeed="0">
        <param key="role" value="leader"/>
        <param key="brake.cruise_speed" value="2.1"/>
        <param key="brake.period" value="10.0"/>
        <param key="brake.period_jitter" value="2.0"/>
        <param key="brake.decel" value="3.0"/>
        <param key="brake.min_speed" value="0.5"/>
        <param key="brake.hold" value="1.5"/>
        <param key="brake.accel" value="1.5"/>
    </vehicle>
    <vehicle id="f2" type="leader_car" route="ego_route" depart="0" departLane="best"
             departPos="59.6" departSpeed="0">
        <param key="role" value="leader"/>
        <param key="brake.cruise_speed" value="2.1"/>
        <param key="brake.period" value="10.0"/>
        <param key="brake.period_jitter" value="2.0"/>
        <param key="brake.decel" value="3.0"/>
        <param key="brake.min_speed" value="0.5"/>
        <param key="brake.hold" value="1.5"/>
        <param key="brake.accel" value="1.5"/>
    </vehicle>
</routes>
