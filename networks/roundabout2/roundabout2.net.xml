<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T02:42:41.516462+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="roundabout2.nod.xml"/>
        <edge-files value="roundabout2.edg.xml"/>
    </input>

    <output>
        <output-file value="roundabout2.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="-125.00,-125.00,125.00,125.00" origBoundary="-125.00,-125.00,125.00,125.00" projParameter="!"/>

    <edge id=":rE_0" function="internal">
        <lane id=":rE_0_0" index="0" speed="8.07" length="9.57" width="4.00" shape="32.37,5.25 29.98,5.57 27.93,6.51 26.23,8.09 24.89,10.29"/>
        <lane id=":rE_0_1" index="1" speed="10.00" length="15.10" width="4.00" shape="32.37,1.75 28.67,2.26 25.49,3.78 22.82,6.32 20.67,9.87"/>
    </edge>
    <edge id=":rE_2" function="internal">
        <lane id=":rE_2_0" index="0" speed="7.23" length="8.90" width="3.50" shape="26.00,-6.91 26.92,-4.65 28.29,-3.04 30.11,-2.07 32.37,-1.75"/>
    </edge>
    <edge id=":rE_3" function="internal">
        <lane id=":rE_3_0" index="0" speed="9.72" length="17.46" width="4.00" shape="26.00,-6.91 27.28,-1.81 27.65,1.88 26.91,5.48 24.89,10.29"/>
        <lane id=":rE_3_1" index="1" speed="9.72" length="17.46" width="4.00" shape="21.96,-6.55 23.14,-1.68 23.42,1.84 22.64,5.27 20.67,9.87"/>
    </edge>
    <edge id=":rN_0" function="internal">
        <lane id=":rN_0_0" index="0" speed="8.07" length="9.57" width="4.00" shape="-5.25,32.37 -5.57,29.98 -6.51,27.93 -8.09,26.23 -10.29,24.89"/>
        <lane id=":rN_0_1" index="1" speed="10.00" length="15.10" width="4.00" shape="-1.75,32.37 -2.26,28.67 -3.78,25.49 -6.32,22.82 -9.87,20.67"/>
    </edge>
    <edge id=":rN_2" function="internal">
        <lane id=":rN_2_0" index="0" speed="7.23" length="8.90" width="3.50" shape="6.91,26.00 4.65,26.92 3.04,28.29 2.07,30.11 1.75,32.37"/>
    </edge>
    <edge id=":rN_3" function="internal">
        <lane id=":rN_3_0" index="0" speed="9.72" length="17.46" width="4.00" shape="6.91,26.00 1.81,27.28 -1.88,27.65 -5.48,26.91 -10.29,24.89"/>
        <lane id=":rN_3_1" index="1" speed="9.72" length="17.46" width="4.00" shape="6.55,21.96 1.68,23.14 -1.84,23.42 -5.27,22.64 -9.87,20.67"/>
    </edge>
    <edge id=":rS_0" function="internal">
        <lane id=":rS_0_0" index="0" speed="8.07" length="9.57" width="4.00" shape="5.25,-32.37 5.57,-29.98 6.51,-27.93 8.09,-26.23 10.29,-24.89"/>
        <lane id=":rS_0_1" index="1" speed="10.00" length="15.10" width="4.00" shape="1.75,-32.37 2.26,-28.67 3.78,-25.49 6.32,-22.82 9.87,-20.67"/>
    </edge>
    <edge id=":rS_2" function="internal">
        <lane id=":rS_2_0" index="0" speed="7.23" length="8.90" width="3.50" shape="-6.91,-26.00 -4.65,-26.92 -3.04,-28.29 -2.07,-30.11 -1.75,-32.37"/>
    </edge>
    <edge id=":rS_3" function="internal">
        <lane id=":rS_3_0" index="0" speed="9.72" length="17.46" width="4.00" shape="-6.91,-26.00 -1.81,-27.28 1.88,-27.65 5.48,-26.91 10.29,-24.89"/>
        <lane id=":rS_3_1" index="1" speed="9.72" length="17.46" width="4.00" shape="-6.55,-21.96 -1.68,-23.14 1.84,-23.42 5.27,-22.64 9.87,-20.67"/>
    </edge>
    <edge id=":rW_0" function="internal">
        <lane id=":rW_0_0" index="0" speed="7.23" length="8.90" width="3.50" shape="-26.00,6.91 -26.92,4.65 -28.29,3.04 -30.11,2.07 -32.37,1.75"/>
    </edge>
    <edge id=":rW_1" function="internal">
        <lane id=":rW_1_0" index="0" speed="9.72" length="17.46" width="4.00" shape="-26.00,6.91 -27.28,1.81 -27.65,-1.88 -26.91,-5.48 -24.89,-10.29"/>
        <lane id=":rW_1_1" index="1" speed="9.72" length="17.46" width="4.00" shape="-21.96,6.55 -23.14,1.68 -23.42,-1.84 -22.64,-5.27 -20.67,-9.87"/>
    </edge>
    <edge id=":rW_3" function="internal">
        <lane id=":rW_3_0" index="0" speed="8.07" length="9.57" width="4.00" shape="-32.37,-5.25 -29.98,-5.57 -27.93,-6.51 -26.23,-8.09 -24.89,-10.29"/>
        <lane id=":rW_3_1" index="1" speed="10.00" length="15.10" width="4.00" shape="-32.37,-1.75 -28.67,-2.26 -25.49,-3.78 -22.82,-6.32 -20.67,-9.87"/>
    </edge>

    <edge id="E_in" from="aE" to="rE" priority="1">
        <lane id="E_in_0" index="0" speed="13.89" length="92.63" width="3.50" shape="125.00,5.25 32.37,5.25"/>
        <lane id="E_in_1" index="1" speed="13.89" length="92.63" width="3.50" shape="125.00,1.75 32.37,1.75"/>
    </edge>
    <edge id="E_out" from="rE" to="aE" priority="1">
        <lane id="E_out_0" index="0" speed="13.89" length="92.63" width="3.50" shape="32.37,-1.75 125.00,-1.75"/>
    </edge>
    <edge id="N_in" from="aN" to="rN" priority="1">
        <lane id="N_in_0" index="0" speed="13.89" length="92.63" width="3.50" shape="-5.25,125.00 -5.25,32.37"/>
        <lane id="N_in_1" index="1" speed="13.89" length="92.63" width="3.50" shape="-1.75,125.00 -1.75,32.37"/>
    </edge>
    <edge id="N_out" from="rN" to="aN" priority="1">
        <lane id="N_out_0" index="0" speed="13.89" length="92.63" width="3.50" shape="1.75,32.37 1.75,125.00"/>
    </edge>
    <edge id="S_in" from="aS" to="rS" priority="1">
        <lane id="S_in_0" index="0" speed="13.89" length="92.63" width="3.50" shape="5.25,-125.00 5.25,-32.37"/>
        <lane id="S_in_1" index="1" speed="13.89" length="92.63" width="3.50" shape="1.75,-125.00 1.75,-32.37"/>
    </edge>
    <edge id="S_out" from="rS" to="aS" priority="1">
        <lane id="S_out_0" index="0" speed="13.89" length="92.63" width="3.50" shape="-1.75,-32.37 -1.75,-125.00"/>
    </edge>
    <edge id="W_in" from="aW" to="rW" priority="1">
        <lane id="W_in_0" index="0" speed="13.89" length="92.63" width="3.50" shape="-125.00,-5.25 -32.37,-5.25"/>
        <lane id="W_in_1" index="1" speed="13.89" length="92.63" width="3.50" shape="-125.00,-1.75 -32.37,-1.75"/>
    </edge>
    <edge id="W_out" from="rW" to="aW" priority="1">
        <lane id="W_out_0" index="0" speed="13.89" length="92.63" width="3.50" shape="-32.37,1.75 -125.00,1.75"/>
    </edge>
    <edge id="ring_EN" from="rE" to="rN" priority="2" spreadType="center" shape="25.00,0.00 24.62,4.34 23.49,8.55 21.65,12.50 19.15,16.07 16.07,19.15 12.50,21.65 8.55,23.49 4.34,24.62 0.00,25.00">
        <lane id="ring_EN_0" index="0" speed="9.72" length="21.99" width="4.00" shape="24.89,10.29 23.39,13.50 20.69,17.36 17.36,20.69 13.50,23.39 9.24,25.38 6.91,26.00"/>
        <lane id="ring_EN_1" index="1" speed="9.72" length="21.99" width="4.00" shape="20.67,9.87 19.91,11.50 17.61,14.78 14.78,17.61 11.50,19.91 7.86,21.60 6.55,21.96"/>
    </edge>
    <edge id="ring_NW" from="rN" to="rW" priority="2" spreadType="center" shape="0.00,25.00 -4.34,24.62 -8.55,23.49 -12.50,21.65 -16.07,19.15 -19.15,16.07 -21.65,12.50 -23.49,8.55 -24.62,4.34 -25.00,0.00">
        <lane id="ring_NW_0" index="0" speed="9.72" length="21.99" width="4.00" shape="-10.29,24.89 -13.50,23.39 -17.36,20.69 -20.69,17.36 -23.39,13.50 -25.38,9.24 -26.00,6.91"/>
        <lane id="ring_NW_1" index="1" speed="9.72" length="21.99" width="4.00" shape="-9.87,20.67 -11.50,19.91 -14.78,17.61 -17.61,14.78 -19.91,11.50 -21.60,7.86 -21.96,6.55"/>
    </edge>
    <edge id="ring_SE" from="rS" to="rE" priority="2" spreadType="center" shape="0.00,-25.00 4.34,-24.62 8.55,-23.49 12.50,-21.65 16.07,-19.15 19.15,-16.07 21.65,-12.50 23.49,-8.55 24.62,-4.34 25.00,0.00">
        <lane id="ring_SE_0" index="0" speed="9.72" length="21.99" width="4.00" shape="10.29,-24.89 13.50,-23.39 17.36,-20.69 20.69,-17.36 23.39,-13.50 25.38,-9.24 26.00,-6.91"/>
        <lane id="ring_SE_1" index="1" speed="9.72" length="21.99" width="4.00" shape="9.87,-20.67 11.50,-19.91 14.78,-17.61 17.61,-14.78 19.91,-11.50 21.60,-7.86 21.96,-6.55"/>
    </edge>
    <edge id="ring_WS" from="rW" to="rS" priority="2" spreadType="center" shape="-25.00,0.00 -24.62,-4.34 -23.49,-8.55 -21.65,-12.50 -19.15,-16.07 -16.07,-19.15 -12.50,-21.65 -8.55,-23.49 -4.34,-24.62 0.00,-25.00">
        <lane id="ring_WS_0" index="0" speed="9.72" length="21.99" width="4.00" shape="-24.89,-10.29 -23.39,-13.50 -20.69,-17.36 -17.36,-20.69 -13.50,-23.39 -9.24,-25.38 -6.91,-26.00"/>
        <lane id="ring_WS_1" index="1" speed="9.72" length="21.99" width="4.00" shape="-20.67,-9.87 -19.91,-11.50 -17.61,-14.78 -14.78,-17.61 -11.50,-19.91 -7.86,-21.60 -6.55,-21.96"/>
    </edge>

    <junction id="aE" type="dead_end" x="125.00" y="0.00" incLanes="E_out_0" intLanes="" shape="125.00,0.00 125.00,-3.50 125.00,0.00"/>
    <junction id="aN" type="dead_end" x="0.00" y="125.00" incLanes="N_out_0" intLanes="" shape="0.00,125.00 3.50,125.00 0.00,125.00"/>
    <junction id="aS" type="dead_end" x="0.00" y="-125.00" incLanes="S_out_0" intLanes="" shape="0.00,-125.00 -3.50,-125.00 0.00,-125.00"/>
    <junction id="aW" type="dead_end" x="-125.00" y="0.00" incLanes="W_out_0" intLanes="" shape="-125.00,0.00 -125.00,3.50 -125.00,0.00"/>
    <junction id="rE" type="priority" x="25.00" y="0.00" incLanes="E_in_0 E_in_1 ring_SE_0 ring_SE_1" intLanes=":rE_0_0 :rE_0_1 :rE_2_0 :rE_3_0 :rE_3_1" shape="32.37,7.00 32.37,-3.50 30.39,-3.90 29.59,-4.40 28.94,-5.09 28.41,-5.99 28.02,-7.09 19.93,-6.37 20.79,-2.99 21.26,-0.38 21.30,1.82 20.89,3.99 19.99,6.48 18.56,9.66 26.99,10.50 28.32,8.56 29.15,7.88 30.11,7.39 31.18,7.10">
        <request index="0" response="01000" foes="01000" cont="0"/>
        <request index="1" response="11000" foes="11000" cont="0"/>
        <request index="2" response="00000" foes="00000" cont="0"/>
        <request index="3" response="00000" foes="00011" cont="0"/>
        <request index="4" response="00000" foes="00010" cont="0"/>
    </junction>
    <junction id="rN" type="priority" x="0.00" y="25.00" incLanes="N_in_0 N_in_1 ring_EN_0 ring_EN_1" intLanes=":rN_0_0 :rN_0_1 :rN_2_0 :rN_3_0 :rN_3_1" shape="-7.00,32.37 3.50,32.37 3.90,30.39 4.40,29.59 5.09,28.94 5.99,28.41 7.09,28.02 6.37,19.93 2.99,20.79 0.38,21.26 -1.82,21.30 -3.99,20.89 -6.48,19.99 -9.66,18.56 -10.50,26.99 -8.56,28.32 -7.88,29.15 -7.39,30.11 -7.10,31.18">
        <request index="0" response="01000" foes="01000" cont="0"/>
        <request index="1" response="11000" foes="11000" cont="0"/>
        <request index="2" response="00000" foes="00000" cont="0"/>
        <request index="3" response="00000" foes="00011" cont="0"/>
        <request index="4" response="00000" foes="00010" cont="0"/>
    </junction>
    <junction id="rS" type="priority" x="0.00" y="-25.00" incLanes="S_in_0 S_in_1 ring_WS_0 ring_WS_1" intLanes=":rS_0_0 :rS_0_1 :rS_2_0 :rS_3_0 :rS_3_1" shape="9.66,-18.56 10.50,-26.99 8.56,-28.32 7.88,-29.15 7.39,-30.11 7.10,-31.18 7.00,-32.37 -3.50,-32.37 -3.90,-30.39 -4.40,-29.59 -5.09,-28.94 -5.99,-28.41 -7.09,-28.02 -6.37,-19.93 -2.99,-20.79 -0.38,-21.26 1.82,-21.30 3.99,-20.89 6.48,-19.99">
        <request index="0" response="01000" foes="01000" cont="0"/>
        <request index="1" response="11000" foes="11000" cont="0"/>
        <request index="2" response="00000" foes="00000" cont="0"/>
        <request index="3" response="00000" foes="00011" cont="0"/>
        <request index="4" response="00000" foes="00010" cont="0"/>
    </junction>
    <junction id="rW" type="priority" x="-25.00" y="0.00" incLanes="ring_NW_0 ring_NW_1 W_in_0 W_in_1" intLanes=":rW_0_0 :rW_1_0 :rW_1_1 :rW_3_0 :rW_3_1" shape="-28.02,7.09 -19.93,6.37 -20.79,2.99 -21.26,0.38 -21.30,-1.82 -20.89,-3.99 -19.99,-6.48 -18.56,-9.66 -26.99,-10.50 -28.32,-8.56 -29.15,-7.88 -30.11,-7.39 -31.18,-7.10 -32.37,-7.00 -32.37,3.50 -30.39,3.90 -29.59,4.40 -28.94,5.09 -28.41,5.99">
        <request index="0" response="00000" foes="00000" cont="0"/>
        <request index="1" response="00000" foes="11000" cont="0"/>
        <request index="2" response="00000" foes="10000" cont="0"/>
        <request index="3" response="00010" foes="00010" cont="0"/>
        <request index="4" response="00110" foes="00110" cont="0"/>
    </junction>

    <connection from="E_in" to="ring_EN" fromLane="0" toLane="0" via=":rE_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="E_in" to="ring_EN" fromLane="1" toLane="1" via=":rE_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="N_in" to="ring_NW" fromLane="0" toLane="0" via=":rN_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="N_in" to="ring_NW" fromLane="1" toLane="1" via=":rN_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="S_in" to="ring_SE" fromLane="0" toLane="0" via=":rS_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="S_in" to="ring_SE" fromLane="1" toLane="1" via=":rS_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="W_in" to="ring_WS" fromLane="0" toLane="0" via=":rW_3_0" dir="r" state="m" visibility="9.00"/>
    <connection from="W_in" to="ring_WS" fromLane="1" toLane="1" via=":rW_3_1" dir="r" state="m" visibility="9.00"/>
    <connection from="ring_EN" to="N_out" fromLane="0" toLane="0" via=":rN_2_0" dir="r" state="M"/>
    <connection from="ring_EN" to="ring_NW" fromLane="0" toLane="0" via=":rN_3_0" dir="s" state="M"/>
    <connection from="ring_EN" to="ring_NW" fromLane="1" toLane="1" via=":rN_3_1" dir="s" state="M"/>
    <connection from="ring_NW" to="W_out" fromLane="0" toLane="0" via=":rW_0_0" dir="r" state="M"/>
    <connection from="ring_NW" to="ring_WS" fromLane="0" toLane="0" via=":rW_1_0" dir="s" state="M"/>
    <connection from="ring_NW" to="ring_WS" fromLane="1" toLane="1" via=":rW_1_1" dir="s" state="M"/>
    <connection from="ring_SE" to="E_out" fromLane="0" toLane="0" via=":rE_2_0" dir="r" state="M"/>
    <connection from="ring_SE" to="ring_EN" fromLane="0" toLane="0" via=":rE_3_0" dir="s" state="M"/>
    <connection from="ring_SE" to="ring_EN" fromLane="1" toLane="1" via=":rE_3_1" dir="s" state="M"/>
    <connection from="ring_WS" to="S_out" fromLane="0" toLane="0" via=":rS_2_0" dir="r" state="M"/>
    <connection from="ring_WS" to="ring_SE" fromLane="0" toLane="0" via=":rS_3_0" dir="s" state="M"/>
    <connection from="ring_WS" to="ring_SE" fromLane="1" toLane="1" via=":rS_3_1" dir="s" state="M"/>

    <connection from=":rE_0" to="ring_EN" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rE_0" to="ring_EN" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":rE_2" to="E_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rE_3" to="ring_EN" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rE_3" to="ring_EN" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":rN_0" to="ring_NW" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rN_0" to="ring_NW" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":rN_2" to="N_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rN_3" to="ring_NW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rN_3" to="ring_NW" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":rS_0" to="ring_SE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rS_0" to="ring_SE" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":rS_2" to="S_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rS_3" to="ring_SE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rS_3" to="ring_SE" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":rW_0" to="W_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rW_1" to="ring_WS" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":rW_1" to="ring_WS" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":rW_3" to="ring_WS" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":rW_3" to="ring_WS" fromLane="1" toLane="1" dir="r" state="M"/>

    <roundabout nodes="rE rN rS rW" edges="ring_EN ring_NW ring_SE ring_WS"/>

</net>
