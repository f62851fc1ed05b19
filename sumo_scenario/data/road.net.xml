<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13T02:13:21.664176+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="/work/main/sumo_scenario/data/road.nod.xml"/>
        <edge-files value="/work/main/sumo_scenario/data/road.edg.xml"/>
    </input>

    <output>
        <output-file value="/work/main/sumo_scenario/data/road.net.xml.tmp"/>
    </output>

    <junctions>
        <no-internal-links value="true"/>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1000.00,0.00" origBoundary="0.00,0.00,1000.00,0.00" projParameter="!"/>

    <edge id="ego_road" from="west" to="east" priority="-1">
        <lane id="ego_road_0" index="0" allow="pedestrian" speed="13.90" length="1000.00" width="2.00" shape="0.00,-4.50 1000.00,-4.50"/>
        <lane id="ego_road_1" index="1" disallow="pedestrian" speed="13.90" length="1000.00" width="3.50" shape="0.00,-1.75 1000.00,-1.75"/>
    </edge>
    <edge id="oncoming_road" from="east" to="west" priority="-1">
        <lane id="oncoming_road_0" index="0" allow="pedestrian" speed="13.90" length="1000.00" width="2.00" shape="1000.00,4.50 0.00,4.50"/>
        <lane id="oncoming_road_1" index="1" disallow="pedestrian" speed="13.90" length="1000.00" width="3.50" shape="1000.00,1.75 0.00,1.75"/>
    </edge>

    <junction id="east" type="dead_end" x="1000.00" y="0.00" incLanes="ego_road_0 ego_road_1" intLanes="" shape="1000.00,0.00 1000.00,-5.50 1000.00,0.00"/>
    <junction id="west" type="dead_end" x="0.00" y="0.00" incLanes="oncoming_road_0 oncoming_road_1" intLanes="" shape="0.00,0.00 0.00,5.50 0.00,0.00"/>

</net>
