<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T02:42:41.390066+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="roundabout.nod.xml"/>
        <edge-files value="roundabout.edg.xml"/>
    </input>

    <output>
        <output-file value="roundabout.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="-120.00,-120.00,120.00,120.00" origBoundary="-120.00,-120.00,120.00,120.00" projParameter="!"/>

    <edge id=":rE_0" function="internal">
        <lane id=":rE_0_0" index="0" speed="7.77" length="8.83" width="4.00" shape="25.37,1.75 23.38,2.07 21.62,3.03 20.08,4.63 18.78,6.86"/>
    </edge>
    <edge id=":rE_1" function="internal">
        <lane id=":rE_1_0" index="0" speed="7.82" length="8.83" width="3.50" shape="18.78,-6.86 20.08,-4.63 21.62,-3.03 23.38,-2.07 25.37,-1.75"/>
    </edge>
    <edge id=":rE_2" function="internal">
        <lane id=":rE_2_0" index="0" speed="8.33" length="14.18" width="4.00" shape="18.78,-6.86 19.98,-3.43 20.38,0.00 19.98,3.43 18.78,6.86"/>
    </edge>
    <edge id=":rN_0" function="internal">
        <lane id=":rN_0_0" index="0" speed="7.77" length="8.83" width="4.00" shape="-1.75,25.37 -2.07,23.38 -3.03,21.62 -4.63,20.08 -6.86,18.78"/>
    </edge>
    <edge id=":rN_1" function="internal">
        <lane id=":rN_1_0" index="0" speed="7.82" length="8.83" width="3.50" shape="6.86,18.78 4.63,20.08 3.03,21.62 2.07,23.38 1.75,25.37"/>
    </edge>
    <edge id=":rN_2" function="internal">
        <lane id=":rN_2_0" index="0" speed="8.33" length="14.18" width="4.00" shape="6.86,18.78 3.43,19.98 0.00,20.38 -3.43,19.98 -6.86,18.78"/>
    </edge>
    <edge id=":rS_0" function="internal">
        <lane id=":rS_0_0" index="0" speed="7.77" length="8.83" width="4.00" shape="1.75,-25.37 2.07,-23.38 3.03,-21.62 4.63,-20.08 6.86,-18.78"/>
    </edge>
    <edge id=":rS_1" function="internal">
        <lane id=":rS_1_0" index="0" speed="7.82" length="8.83" width="3.50" shape="-6.86,-18.78 -4.63,-20.08 -3.03,-21.62 -2.07,-23.38 -1.75,-25.37"/>
    </edge>
    <edge id=":rS_2" function="internal">
        <lane id=":rS_2_0" index="0" speed="8.33" length="14.18" width="4.00" shape="-6.86,-18.78 -3.43,-19.98 0.00,-20.38 3.43,-19.98 6.86,-18.78"/>
    </edge>
    <edge id=":rW_0" function="internal">
        <lane id=":rW_0_0" index="0" speed="7.82" length="8.83" width="3.50" shape="-18.78,6.86 -20.08,4.63 -21.62,3.03 -23.38,2.07 -25.37,1.75"/>
    </edge>
    <edge id=":rW_1" function="internal">
        <lane id=":rW_1_0" index="0" speed="8.33" length="14.18" width="4.00" shape="-18.78,6.86 -19.98,3.43 -20.38,0.00 -19.98,-3.43 -18.78,-6.86"/>
    </edge>
    <edge id=":rW_2" function="internal">
        <lane id=":rW_2_0" index="0" speed="7.77" length="8.83" width="4.00" shape="-25.37,-1.75 -23.38,-2.07 -21.62,-3.03 -20.08,-4.63 -18.78,-6.86"/>
    </edge>

    <edge id="E_in" from="aE" to="rE" priority="1">
        <lane id="E_in_0" index="0" speed="13.89" length="94.63" width="3.50" shape="120.00,1.75 25.37,1.75"/>
    </edge>
    <edge id="E_out" from="rE" to="aE" priority="1">
        <lane id="E_out_0" index="0" speed="13.89" length="94.63" width="3.50" shape="25.37,-1.75 120.00,-1.75"/>
    </edge>
    <edge id="N_in" from="aN" to="rN" priority="1">
        <lane id="N_in_0" index="0" speed="13.89" length="94.63" width="3.50" shape="-1.75,120.00 -1.75,25.37"/>
    </edge>
    <edge id="N_out" from="rN" to="aN" priority="1">
        <lane id="N_out_0" index="0" speed="13.89" length="94.63" width="3.50" shape="1.75,25.37 1.75,120.00"/>
    </edge>
    <edge id="S_in" from="aS" to="rS" priority="1">
        <lane id="S_in_0" index="0" speed="13.89" length="94.63" width="3.50" shape="1.75,-120.00 1.75,-25.37"/>
    </edge>
    <edge id="S_out" from="rS" to="aS" priority="1">
        <lane id="S_out_0" index="0" speed="13.89" length="94.63" width="3.50" shape="-1.75,-25.37 -1.75,-120.00"/>
    </edge>
    <edge id="W_in" from="aW" to="rW" priority="1">
        <lane id="W_in_0" index="0" speed="13.89" length="94.63" width="3.50" shape="-120.00,-1.75 -25.37,-1.75"/>
    </edge>
    <edge id="W_out" from="rW" to="aW" priority="1">
        <lane id="W_out_0" index="0" speed="13.89" length="94.63" width="3.50" shape="-25.37,1.75 -120.00,1.75"/>
    </edge>
    <edge id="ring_EN" from="rE" to="rN" priority="2" spreadType="center" shape="20.00,0.00 19.70,3.47 18.79,6.84 17.32,10.00 15.32,12.86 12.86,15.32 10.00,17.32 6.84,18.79 3.47,19.70 0.00,20.00">
        <lane id="ring_EN_0" index="0" speed="8.33" length="17.38" width="4.00" shape="18.78,6.86 17.32,10.00 15.32,12.86 12.86,15.32 10.00,17.32 6.86,18.78"/>
    </edge>
    <edge id="ring_NW" from="rN" to="rW" priority="2" spreadType="center" shape="0.00,20.00 -3.47,19.70 -6.84,18.79 -10.00,17.32 -12.86,15.32 -15.32,12.86 -17.32,10.00 -18.79,6.84 -19.70,3.47 -20.00,0.00">
        <lane id="ring_NW_0" index="0" speed="8.33" length="17.38" width="4.00" shape="-6.86,18.78 -10.00,17.32 -12.86,15.32 -15.32,12.86 -17.32,10.00 -18.78,6.86"/>
    </edge>
    <edge id="ring_SE" from="rS" to="rE" priority="2" spreadType="center" shape="0.00,-20.00 3.47,-19.70 6.84,-18.79 10.00,-17.32 12.86,-15.32 15.32,-12.86 17.32,-10.00 18.79,-6.84 19.70,-3.47 20.00,0.00">
        <lane id="ring_SE_0" index="0" speed="8.33" length="17.38" width="4.00" shape="6.86,-18.78 10.00,-17.32 12.86,-15.32 15.32,-12.86 17.32,-10.00 18.78,-6.86"/>
    </edge>
    <edge id="ring_WS" from="rW" to="rS" priority="2" spreadType="center" shape="-20.00,0.00 -19.70,-3.47 -18.79,-6.84 -17.32,-10.00 -15.32,-12.86 -12.86,-15.32 -10.00,-17.32 -6.84,-18.79 -3.47,-19.70 0.00,-20.00">
        <lane id="ring_WS_0" index="0" speed="8.33" length="17.38" width="4.00" shape="-18.78,-6.86 -17.32,-10.00 -15.32,-12.86 -12.86,-15.32 -10.00,-17.32 -6.86,-18.78"/>
    </edge>

    <junction id="aE" type="dead_end" x="120.00" y="0.00" incLanes="E_out_0" intLanes="" shape="120.00,0.00 120.00,-3.50 120.00,0.00"/>
    <junction id="aN" type="dead_end" x="0.00" y="120.00" incLanes="N_out_0" intLanes="" shape="0.00,120.00 3.50,120.00 0.00,120.00"/>
    <junction id="aS" type="dead_end" x="0.00" y="-120.00" incLanes="S_out_0" intLanes="" shape="0.00,-120.00 -3.50,-120.00 0.00,-120.00"/>
    <junction id="aW" type="dead_end" x="-120.00" y="0.00" incLanes="W_out_0" intLanes="" shape="-120.00,0.00 -120.00,3.50 -120.00,0.00"/>
    <junction id="rE" type="priority" x="20.00" y="0.00" incLanes="E_in_0 ring_SE_0" intLanes=":rE_0_0 :rE_1_0 :rE_2_0" shape="25.37,3.50 25.37,-3.50 23.26,-3.89 22.43,-4.39 21.74,-5.08 21.20,-5.97 20.80,-7.05 16.67,-6.66 17.53,-4.44 18.04,-2.22 18.22,0.00 18.04,2.22 17.53,4.44 16.67,6.66 20.80,7.05 21.74,5.08 22.43,4.39 23.26,3.89 24.24,3.60">
        <request index="0" response="100" foes="100" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="001" cont="0"/>
    </junction>
    <junction id="rN" type="priority" x="0.00" y="20.00" incLanes="N_in_0 ring_EN_0" intLanes=":rN_0_0 :rN_1_0 :rN_2_0" shape="-3.50,25.37 3.50,25.37 3.89,23.26 4.39,22.43 5.08,21.74 5.97,21.20 7.05,20.80 6.66,16.67 4.44,17.53 2.22,18.04 0.00,18.22 -2.22,18.04 -4.44,17.53 -6.66,16.67 -7.05,20.80 -5.08,21.74 -4.39,22.43 -3.89,23.26 -3.60,24.24">
        <request index="0" response="100" foes="100" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="001" cont="0"/>
    </junction>
    <junction id="rS" type="priority" x="0.00" y="-20.00" incLanes="S_in_0 ring_WS_0" intLanes=":rS_0_0 :rS_1_0 :rS_2_0" shape="6.66,-16.67 7.05,-20.80 5.08,-21.74 4.39,-22.43 3.89,-23.26 3.60,-24.24 3.50,-25.37 -3.50,-25.37 -3.89,-23.26 -4.39,-22.43 -5.08,-21.74 -5.97,-21.20 -7.05,-20.80 -6.66,-16.67 -4.44,-17.53 -2.22,-18.04 0.00,-18.22 2.22,-18.04 4.44,-17.53">
        <request index="0" response="100" foes="100" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="001" cont="0"/>
    </junction>
    <junction id="rW" type="priority" x="-20.00" y="0.00" incLanes="ring_NW_0 W_in_0" intLanes=":rW_0_0 :rW_1_0 :rW_2_0" shape="-20.80,7.05 -16.67,6.66 -17.53,4.44 -18.04,2.22 -18.22,0.00 -18.04,-2.22 -17.53,-4.44 -16.67,-6.66 -20.80,-7.05 -21.74,-5.08 -22.43,-4.39 -23.26,-3.89 -24.24,-3.60 -25.37,-3.50 -25.37,3.50 -23.26,3.89 -22.43,4.39 -21.74,5.08 -21.20,5.97">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="100" cont="0"/>
        <request index="2" response="010" foes="010" cont="0"/>
    </junction>

    <connection from="E_in" to="ring_EN" fromLane="0" toLane="0" via=":rE_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="N_in" to="ring_NW" fromLane="0" toLane="0" via=":rN_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="S_in" to="ring_SE" fromLane="0" toLane="0" via=":rS_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="W_in" to="ring_WS" fromLane="0" toLane="0" via=":rW_2_0" dir="r" state="m" visibility="9.00"/>
    <connection from="ring_EN" to="N_out" fromLane="0" toLane="0" via=":rN_1_0" dir="r" state="M"/>
    <connection from="ring_EN" to="ring_NW" fromLane="0" toLane="0" via=":rN_2_0" dir="s" state="M"/>
    <connection from="ring_NW" to="W_out" fromLane="0" toLane="0" via=":rW_0_0" dir="r" state="M"/>
    <connection from="ring_NW" to="ring_WS" fromLane="0" toLane="0" via=":rW_1_0" dir="s" state="M"/>
    <connection from="ring_SE" to="E_out" fromLane="0" toLane="0" via=":rE_1_0" dir="r" state="M"/>
    <connection from="ring_SE" to="ring_EN" fromLane="0" toLane="0" via=":rE_2_0" dir="s" state="M"/>
    <connection from="ring_WS" to="S_out" fromLane="0" toLane="0" via=":rS_1_0" dir="r" state="M"/>
    <connection from="ring_WS" to="ring_SE" fromLane="0" toLane="0" via=":rS_2_0" dir="s" state="M"/>

    <connection from=":rE_0" to="ring_EN" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rE_1" to="E_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rE_2" to="ring_EN" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rN_0" to="ring_NW" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rN_1" to="N_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rN_2" to="ring_NW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rS_0" to="ring_SE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rS_1" to="S_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rS_2" to="ring_SE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rW_0" to="W_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rW_1" to="ring_WS" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rW_2" to="ring_WS" fromLane="0" toLane="0" dir="r" state="M"/>

    <roundabout nodes="rE rN rS rW" edges="ring_EN ring_NW ring_SE ring_WS"/>

</net>
