<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T02:42:41.269824+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="merge.nod.xml"/>
        <edge-files value="merge.edg.xml"/>
        <connection-files value="merge.con.xml"/>
    </input>

    <output>
        <output-file value="merge.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,-68.00,1000.00,0.00" origBoundary="0.00,-68.00,1000.00,0.00" projParameter="!"/>

    <edge id=":m1_0" function="internal">
        <lane id=":m1_0_0" index="0" speed="27.78" length="3.00" width="3.50" shape="398.50,-5.25 401.50,-5.25"/>
        <lane id=":m1_0_1" index="1" speed="27.78" length="3.00" width="3.50" shape="398.50,-1.75 401.50,-1.75"/>
    </edge>
    <edge id=":m1_2" function="internal">
        <lane id=":m1_2_0" index="0" speed="25.00" length="3.47" width="3.50" shape="398.50,-10.50 401.50,-8.75"/>
    </edge>
    <edge id=":m2_0" function="internal">
        <lane id=":m2_0_0" index="0" speed="27.78" length="8.00" width="3.50" shape="576.00,-5.25 584.00,-5.25"/>
        <lane id=":m2_0_1" index="1" speed="27.78" length="8.00" width="3.50" shape="576.00,-1.75 584.00,-1.75"/>
    </edge>

    <edge id="acc" from="m1" to="m2" priority="3">
        <lane id="acc_0" index="0" speed="27.78" length="174.50" width="3.50" acceleration="1" shape="401.50,-8.75 576.00,-8.75"/>
        <lane id="acc_1" index="1" speed="27.78" length="174.50" width="3.50" shape="401.50,-5.25 576.00,-5.25"/>
        <lane id="acc_2" index="2" speed="27.78" length="174.50" width="3.50" shape="401.50,-1.75 576.00,-1.75"/>
    </edge>
    <edge id="down" from="m2" to="m3" priority="3">
        <lane id="down_0" index="0" speed="27.78" length="416.00" width="3.50" shape="584.00,-5.25 1000.00,-5.25"/>
        <lane id="down_1" index="1" speed="27.78" length="416.00" width="3.50" shape="584.00,-1.75 1000.00,-1.75"/>
    </edge>
    <edge id="ramp" from="r0" to="m1" priority="2" shape="180.00,-68.00 300.00,-24.00 390.00,-8.75 400.00,-8.75">
        <lane id="ramp_0" index="0" speed="22.22" length="226.98" width="3.50" shape="180.60,-69.64 300.45,-25.70 390.15,-10.50 398.50,-10.50"/>
    </edge>
    <edge id="up" from="m0" to="m1" priority="3">
        <lane id="up_0" index="0" speed="27.78" length="398.50" width="3.50" shape="0.00,-5.25 398.50,-5.25"/>
        <lane id="up_1" index="1" speed="27.78" length="398.50" width="3.50" shape="0.00,-1.75 398.50,-1.75"/>
    </edge>

    <junction id="m0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-7.00"/>
    <junction id="m1" type="priority" x="400.00" y="0.00" incLanes="up_0 up_1 ramp_0" intLanes=":m1_0_0 :m1_0_1 :m1_2_0" shape="401.50,0.00 401.50,-10.50 398.50,-12.25 398.50,0.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="m2" type="priority" x="580.00" y="0.00" incLanes="acc_0 acc_1 acc_2" intLanes=":m2_0_0 :m2_0_1" shape="584.00,0.00 584.00,-7.00 580.96,-7.91 579.04,-9.59 577.81,-10.24 576.00,-10.50 576.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="m3" type="dead_end" x="1000.00" y="0.00" incLanes="down_0 down_1" intLanes="" shape="1000.00,-7.00 1000.00,0.00"/>
    <junction id="r0" type="dead_end" x="180.00" y="-68.00" incLanes="" intLanes="" shape="180.00,-68.00 181.20,-71.29"/>

    <connection from="acc" to="down" fromLane="1" toLane="0" via=":m2_0_0" dir="s" state="M"/>
    <connection from="acc" to="down" fromLane="2" toLane="1" via=":m2_0_1" dir="s" state="M"/>
    <connection from="ramp" to="acc" fromLane="0" toLane="0" via=":m1_2_0" dir="s" state="M"/>
    <connection from="up" to="acc" fromLane="0" toLane="1" via=":m1_0_0" dir="s" state="M"/>
    <connection from="up" to="acc" fromLane="1" toLane="2" via=":m1_0_1" dir="s" state="M"/>

    <connection from=":m1_0" to="acc" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":m1_0" to="acc" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":m1_2" to="acc" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":m2_0" to="down" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":m2_0" to="down" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
