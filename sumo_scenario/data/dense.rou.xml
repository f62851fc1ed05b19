<?xml version="1.0" encoding="UTF-8"?>
<!-- The study's traffic plus denser ego-lane traffic ahead of the leaders: three
     background cars (no role) standing at 75-105 m and SUMO car-followers from then on.
     In the ego lane they are perturbed like the leaders (case c hides them all, case a
     only the nearest vehicle ahead). Use it with
       env: {sumo: {route_files: [sumo_scenario/data/dense.rou.xml]}}               -->
<routes>
    <vType id="ego_car" length="4.8" width="1.85" minGap="0" accel="3.5" decel="8.0"
           emergencyDecel="8.0" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="follower_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="4.5" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="leader_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="9.0" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="slow_car" length="4.8" width="1.85" minGap="2.5" accel="1.5" decel="4.5"
           maxSpeed="5.0" sigma="0"/>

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
    <vehicle id="bg1" type="slow_car" route="ego_route" depart="0" departPos="75" departSpeed="0"/>
    <vehicle id="bg2" type="slow_car" route="ego_route" depart="0" departPos="90" departSpeed="0"/>
    <vehicle id="bg3" type="slow_car" route="ego_route" depart="0" departPos="105" departSpeed="0"/>
</routes>
