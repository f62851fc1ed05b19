<?xml version="1.0" encoding="UTF-8"?>
<!-- The study's traffic plus oncoming cars: a <flow> in the opposite lane.
     Oncoming cars are drawn in the mask (columns 0-1) and never perturbed, since
     perturbation is restricted to the ego lane. Use it with
       env: {sumo: {route_files: [sumo_scenario/data/oncoming.rou.xml]}}            -->
<routes>
    <vType id="ego_car" length="4.8" width="1.85" minGap="0" accel="3.5" decel="8.0"
           emergencyDecel="8.0" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="follower_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="4.5" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="leader_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="9.0" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="oncoming_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           maxSpeed="11.0" sigma="0.5"/>

    <route id="ego_route" edges="ego_road"/>
    <route id="oncoming_route" edges="oncoming_road"/>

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
        <param key="brake.cruise_speed" value="4.0"/>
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
        <param key="brake.cruise_speed" value="4.0"/>
        <param key="brake.period" value="10.0"/>
        <param key="brake.period_jitter" value="2.0"/>
        <param key="brake.decel" value="3.0"/>
        <param key="brake.min_speed" value="0.5"/>
        <param key="brake.hold" value="1.5"/>
        <param key="brake.accel" value="1.5"/>
    </vehicle>

    <!-- oncoming traffic: a car about every 6 s, entering 300 m from the west end (700 m
         along the oncoming edge) at 9 m/s, so it meets the ego within the episode -->
    <flow id="oncoming" type="oncoming_car" route="oncoming_route" begin="0" end="3600"
          period="6" departLane="best" departSpeed="9" departPos="700"/>
</routes>
