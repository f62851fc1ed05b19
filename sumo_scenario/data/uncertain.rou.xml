<?xml version="1.0" encoding="UTF-8"?>
<!-- Traffic whose presence is uncertain: the second study scenario. Three scripted
     leaders f1-f3 stand ahead of the ego; with the env's `traffic` draws (configs/
     study-uncertain.yaml) each episode keeps none to three of them at gaps from close to
     beyond the mask's 40 m, with cruise speeds and braking drawn per leader, so that an
     empty or half-empty ego lane may be free or hidden. The positions and brake.* values
     below are the defaults the draws replace (hold, min_speed, accel and the jitter
     stay). Oncoming traffic is SUMO's own randomness: a vTypeDistribution of cars with
     different speed factors, departing with a probability per second. -->
<routes>
    <vType id="ego_car" length="4.8" width="1.85" minGap="0" accel="3.5" decel="8.0"
           emergencyDecel="8.0" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="follower_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="4.5" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vType id="leader_car" length="4.8" width="1.85" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="9.0" maxSpeed="13.9" sigma="0" carFollowModel="Krauss"/>
    <vTypeDistribution id="oncoming_cars">
        <vType id="oncoming_slow" length="4.8" width="1.85" minGap="2.5" accel="2.6"
               decel="4.5" maxSpeed="11.0" speedFactor="0.7" speedDev="0.1" sigma="0.5"
               probability="0.4"/>
        <vType id="oncoming_fast" length="4.8" width="1.85" minGap="2.5" accel="2.6"
               decel="4.5" maxSpeed="13.9" speedFactor="1.0" speedDev="0.1" sigma="0.5"
               probability="0.6"/>
    </vTypeDistribution>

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
    <vehicle id="f3" type="leader_car" route="ego_route" depart="0" departLane="best"
             departPos="74.4" departSpeed="0">
        <param key="role" value="leader"/>
        <param key="brake.cruise_speed" value="2.1"/>
        <param key="brake.period" value="10.0"/>
        <param key="brake.period_jitter" value="2.0"/>
        <param key="brake.decel" value="3.0"/>
        <param key="brake.min_speed" value="0.5"/>
        <param key="brake.hold" value="1.5"/>
        <param key="brake.accel" value="1.5"/>
    </vehicle>

    <flow id="oncoming" type="oncoming_cars" route="oncoming_route" begin="0" end="3600"
          probability="0.15" departLane="best" departSpeed="max" departPos="700"/>
</routes>
