<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="ego_road" from="west" to="east" numLanes="1" speed="13.9" width="3.5" sidewalkWidth="2.0"/>
    <edge id="oncoming_road" from="east" to="west" numLanes="1" speed="13.9" width="3.5" sidewalkWidth="2.0"/>
</edges>
