<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-25T06:18:07.460915+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="grid.nod.xml"/>
        <edge-files value="grid.edg.xml"/>
        <connection-files value="grid.con.xml"/>
    </input>

    <output>
        <output-file value="grid.net.xml.tmp"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <tls_building>
        <tls.default-type value="static"/>
    </tls_building>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

    <report>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,-750.00,750.00,0.00" origBoundary="0.00,-750.00,750.00,0.00" projParameter="!"/>

    <edge id=":X11_0" function="internal">
        <lane id=":X11_0_0" index="0" speed="11.11" length="14.40" shape="145.20,-146.00 145.20,-160.40"/>
        <lane id=":X11_0_1" index="1" speed="11.11" length="14.40" shape="148.40,-146.00 148.40,-160.40"/>
    </edge>
    <edge id=":X11_2" function="internal">
        <lane id=":X11_2_0" index="0" speed="6.51" length="9.03" shape="148.40,-146.00 148.75,-148.45 149.80,-150.20 151.55,-151.25 154.00,-151.60"/>
    </edge>
    <edge id=":X11_3" function="internal">
        <lane id=":X11_3_0" index="0" speed="6.51" length="9.03" shape="139.60,-154.80 142.05,-155.15 143.80,-156.20 144.85,-157.95 145.20,-160.40"/>
    </edge>
    <edge id=":X11_4" function="internal">
        <lane id=":X11_4_0" index="0" speed="11.11" length="14.40" shape="139.60,-154.80 154.00,-154.80"/>
        <lane id=":X11_4_1" index="1" speed="11.11" length="14.40" shape="139.60,-151.60 154.00,-151.60"/>
    </edge>
    <edge id=":X12_0" function="internal">
        <lane id=":X12_0_0" index="0" speed="11.11" length="14.40" shape="295.20,-146.00 295.20,-160.40"/>
        <lane id=":X12_0_1" index="1" speed="11.11" length="14.40" shape="298.40,-146.00 298.40,-160.40"/>
    </edge>
    <edge id=":X12_2" function="internal">
        <lane id=":X12_2_0" index="0" speed="6.51" length="9.03" shape="298.40,-146.00 298.75,-148.45 299.80,-150.20 301.55,-151.25 304.00,-151.60"/>
    </edge>
    <edge id=":X12_3" function="internal">
        <lane id=":X12_3_0" index="0" speed="6.51" length="9.03" shape="289.60,-154.80 292.05,-155.15 293.80,-156.20 294.85,-157.95 295.20,-160.40"/>
    </edge>
    <edge id=":X12_4" function="internal">
        <lane id=":X12_4_0" index="0" speed="11.11" length="14.40" shape="289.60,-154.80 304.00,-154.80"/>
        <lane id=":X12_4_1" index="1" speed="11.11" length="14.40" shape="289.60,-151.60 304.00,-151.60"/>
    </edge>
    <edge id=":X13_0" function="internal">
        <lane id=":X13_0_0" index="0" speed="11.11" length="14.40" shape="445.20,-146.00 445.20,-160.40"/>
        <lane id=":X13_0_1" index="1" speed="11.11" length="14.40" shape="448.40,-146.00 448.40,-160.40"/>
    </edge>
    <edge id=":X13_2" function="internal">
        <lane id=":X13_2_0" index="0" speed="6.51" length="9.03" shape="448.40,-146.00 448.75,-148.45 449.80,-150.20 451.55,-151.25 454.00,-151.60"/>
    </edge>
    <edge id=":X13_3" function="internal">
        <lane id=":X13_3_0" index="0" speed="6.51" length="9.03" shape="439.60,-154.80 442.05,-155.15 443.80,-156.20 444.85,-157.95 445.20,-160.40"/>
    </edge>
    <edge id=":X13_4" function="internal">
        <lane id=":X13_4_0" index="0" speed="11.11" length="14.40" shape="439.60,-154.80 454.00,-154.80"/>
        <lane id=":X13_4_1" index="1" speed="11.11" length="14.40" shape="439.60,-151.60 454.00,-151.60"/>
    </edge>
    <edge id=":X14_0" function="internal">
        <lane id=":X14_0_0" index="0" speed="11.11" length="14.40" shape="595.20,-146.00 595.20,-160.40"/>
        <lane id=":X14_0_1" index="1" speed="11.11" length="14.40" shape="598.40,-146.00 598.40,-160.40"/>
    </edge>
    <edge id=":X14_2" function="internal">
        <lane id=":X14_2_0" index="0" speed="6.51" length="9.03" shape="598.40,-146.00 598.75,-148.45 599.80,-150.20 601.55,-151.25 604.00,-151.60"/>
    </edge>
    <edge id=":X14_3" function="internal">
        <lane id=":X14_3_0" index="0" speed="6.51" length="9.03" shape="589.60,-154.80 592.05,-155.15 593.80,-156.20 594.85,-157.95 595.20,-160.40"/>
    </edge>
    <edge id=":X14_4" function="internal">
        <lane id=":X14_4_0" index="0" speed="11.11" length="14.40" shape="589.60,-154.80 604.00,-154.80"/>
        <lane id=":X14_4_1" index="1" speed="11.11" length="14.40" shape="589.60,-151.60 604.00,-151.60"/>
    </edge>
    <edge id=":X21_0" function="internal">
        <lane id=":X21_0_0" index="0" speed="11.11" length="14.40" shape="145.20,-296.00 145.20,-310.40"/>
        <lane id=":X21_0_1" index="1" speed="11.11" length="14.40" shape="148.40,-296.00 148.40,-310.40"/>
    </edge>
    <edge id=":X21_2" function="internal">
        <lane id=":X21_2_0" index="0" speed="6.51" length="9.03" shape="148.40,-296.00 148.75,-298.45 149.80,-300.20 151.55,-301.25 154.00,-301.60"/>
    </edge>
    <edge id=":X21_3" function="internal">
        <lane id=":X21_3_0" index="0" speed="6.51" length="9.03" shape="139.60,-304.80 142.05,-305.15 143.80,-306.20 144.85,-307.95 145.20,-310.40"/>
    </edge>
    <edge id=":X21_4" function="internal">
        <lane id=":X21_4_0" index="0" speed="11.11" length="14.40" shape="139.60,-304.80 154.00,-304.80"/>
        <lane id=":X21_4_1" index="1" speed="11.11" length="14.40" shape="139.60,-301.60 154.00,-301.60"/>
    </edge>
    <edge id=":X22_0" function="internal">
        <lane id=":X22_0_0" index="0" speed="11.11" length="14.40" shape="295.20,-296.00 295.20,-310.40"/>
        <lane id=":X22_0_1" index="1" speed="11.11" length="14.40" shape="298.40,-296.00 298.40,-310.40"/>
    </edge>
    <edge id=":X22_2" function="internal">
        <lane id=":X22_2_0" index="0" speed="6.51" length="9.03" shape="298.40,-296.00 298.75,-298.45 299.80,-300.20 301.55,-301.25 304.00,-301.60"/>
    </edge>
    <edge id=":X22_3" function="internal">
        <lane id=":X22_3_0" index="0" speed="6.51" length="9.03" shape="289.60,-304.80 292.05,-305.15 293.80,-306.20 294.85,-307.95 295.20,-310.40"/>
    </edge>
    <edge id=":X22_4" function="internal">
        <lane id=":X22_4_0" index="0" speed="11.11" length="14.40" shape="289.60,-304.80 304.00,-304.80"/>
        <lane id=":X22_4_1" index="1" speed="11.11" length="14.40" shape="289.60,-301.60 304.00,-301.60"/>
    </edge>
    <edge id=":X23_0" function="internal">
        <lane id=":X23_0_0" index="0" speed="11.11" length="14.40" shape="445.20,-296.00 445.20,-310.40"/>
        <lane id=":X23_0_1" index="1" speed="11.11" length="14.40" shape="448.40,-296.00 448.40,-310.40"/>
    </edge>
    <edge id=":X23_2" function="internal">
        <lane id=":X23_2_0" index="0" speed="6.51" length="9.03" shape="448.40,-296.00 448.75,-298.45 449.80,-300.20 451.55,-301.25 454.00,-301.60"/>
    </edge>
    <edge id=":X23_3" function="internal">
        <lane id=":X23_3_0" index="0" speed="6.51" length="9.03" shape="439.60,-304.80 442.05,-305.15 443.80,-306.20 444.85,-307.95 445.20,-310.40"/>
    </edge>
    <edge id=":X23_4" function="internal">
        <lane id=":X23_4_0" index="0" speed="11.11" length="14.40" shape="439.60,-304.80 454.00,-304.80"/>
        <lane id=":X23_4_1" index="1" speed="11.11" length="14.40" shape="439.60,-301.60 454.00,-301.60"/>
    </edge>
    <edge id=":X24_0" function="internal">
        <lane id=":X24_0_0" index="0" speed="11.11" length="14.40" shape="595.20,-296.00 595.20,-310.40"/>
        <lane id=":X24_0_1" index="1" speed="11.11" length="14.40" shape="598.40,-296.00 598.40,-310.40"/>
    </edge>
    <edge id=":X24_2" function="internal">
        <lane id=":X24_2_0" index="0" speed="6.51" length="9.03" shape="598.40,-296.00 598.75,-298.45 599.80,-300.20 601.55,-301.25 604.00,-301.60"/>
    </edge>
    <edge id=":X24_3" function="internal">
        <lane id=":X24_3_0" index="0" speed="6.51" length="9.03" shape="589.60,-304.80 592.05,-305.15 593.80,-306.20 594.85,-307.95 595.20,-310.40"/>
    </edge>
    <edge id=":X24_4" function="internal">
        <lane id=":X24_4_0" index="0" speed="11.11" length="14.40" shape="589.60,-304.80 604.00,-304.80"/>
        <lane id=":X24_4_1" index="1" speed="11.11" length="14.40" shape="589.60,-301.60 604.00,-301.60"/>
    </edge>
    <edge id=":X31_0" function="internal">
        <lane id=":X31_0_0" index="0" speed="11.11" length="14.40" shape="145.20,-446.00 145.20,-460.40"/>
        <lane id=":X31_0_1" index="1" speed="11.11" length="14.40" shape="148.40,-446.00 148.40,-460.40"/>
    </edge>
    <edge id=":X31_2" function="internal">
        <lane id=":X31_2_0" index="0" speed="6.51" length="9.03" shape="148.40,-446.00 148.75,-448.45 149.80,-450.20 151.55,-451.25 154.00,-451.60"/>
    </edge>
    <edge id=":X31_3" function="internal">
        <lane id=":X31_3_0" index="0" speed="6.51" length="9.03" shape="139.60,-454.80 142.05,-455.15 143.80,-456.20 144.85,-457.95 145.20,-460.40"/>
    </edge>
    <edge id=":X31_4" function="internal">
        <lane id=":X31_4_0" index="0" speed="11.11" length="14.40" shape="139.60,-454.80 154.00,-454.80"/>
        <lane id=":X31_4_1" index="1" speed="11.11" length="14.40" shape="139.60,-451.60 154.00,-451.60"/>
    </edge>
    <edge id=":X32_0" function="internal">
        <lane id=":X32_0_0" index="0" speed="11.11" length="14.40" shape="295.20,-446.00 295.20,-460.40"/>
        <lane id=":X32_0_1" index="1" speed="11.11" length="14.40" shape="298.40,-446.00 298.40,-460.40"/>
    </edge>
    <edge id=":X32_2" function="internal">
        <lane id=":X32_2_0" index="0" speed="6.51" length="9.03" shape="298.40,-446.00 298.75,-448.45 299.80,-450.20 301.55,-451.25 304.00,-451.60"/>
    </edge>
    <edge id=":X32_3" function="internal">
        <lane id=":X32_3_0" index="0" speed="6.51" length="9.03" shape="289.60,-454.80 292.05,-455.15 293.80,-456.20 294.85,-457.95 295.20,-460.40"/>
    </edge>
    <edge id=":X32_4" function="internal">
        <lane id=":X32_4_0" index="0" speed="11.11" length="14.40" shape="289.60,-454.80 304.00,-454.80"/>
        <lane id=":X32_4_1" index="1" speed="11.11" length="14.40" shape="289.60,-451.60 304.00,-451.60"/>
    </edge>
    <edge id=":X33_0" function="internal">
        <lane id=":X33_0_0" index="0" speed="11.11" length="14.40" shape="445.20,-446.00 445.20,-460.40"/>
        <lane id=":X33_0_1" index="1" speed="11.11" length="14.40" shape="448.40,-446.00 448.40,-460.40"/>
    </edge>
    <edge id=":X33_2" function="internal">
        <lane id=":X33_2_0" index="0" speed="6.51" length="9.03" shape="448.40,-446.00 448.75,-448.45 449.80,-450.20 451.55,-451.25 454.00,-451.60"/>
    </edge>
    <edge id=":X33_3" function="internal">
        <lane id=":X33_3_0" index="0" speed="6.51" length="9.03" shape="439.60,-454.80 442.05,-455.15 443.80,-456.20 444.85,-457.95 445.20,-460.40"/>
    </edge>
    <edge id=":X33_4" function="internal">
        <lane id=":X33_4_0" index="0" speed="11.11" length="14.40" shape="439.60,-454.80 454.00,-454.80"/>
        <lane id=":X33_4_1" index="1" speed="11.11" length="14.40" shape="439.60,-451.60 454.00,-451.60"/>
    </edge>
    <edge id=":X34_0" function="internal">
        <lane id=":X34_0_0" index="0" speed="11.11" length="14.40" shape="595.20,-446.00 595.20,-460.40"/>
        <lane id=":X34_0_1" index="1" speed="11.11" length="14.40" shape="598.40,-446.00 598.40,-460.40"/>
    </edge>
    <edge id=":X34_2" function="internal">
        <lane id=":X34_2_0" index="0" speed="6.51" length="9.03" shape="598.40,-446.00 598.75,-448.45 599.80,-450.20 601.55,-451.25 604.00,-451.60"/>
    </edge>
    <edge id=":X34_3" function="internal">
        <lane id=":X34_3_0" index="0" speed="6.51" length="9.03" shape="589.60,-454.80 592.05,-455.15 593.80,-456.20 594.85,-457.95 595.20,-460.40"/>
    </edge>
    <edge id=":X34_4" function="internal">
        <lane id=":X34_4_0" index="0" speed="11.11" length="14.40" shape="589.60,-454.80 604.00,-454.80"/>
        <lane id=":X34_4_1" index="1" speed="11.11" length="14.40" shape="589.60,-451.60 604.00,-451.60"/>
    </edge>
    <edge id=":X41_0" function="internal">
        <lane id=":X41_0_0" index="0" speed="11.11" length="14.40" shape="145.20,-596.00 145.20,-610.40"/>
        <lane id=":X41_0_1" index="1" speed="11.11" length="14.40" shape="148.40,-596.00 148.40,-610.40"/>
    </edge>
    <edge id=":X41_2" function="internal">
        <lane id=":X41_2_0" index="0" speed="6.51" length="9.03" shape="148.40,-596.00 148.75,-598.45 149.80,-600.20 151.55,-601.25 154.00,-601.60"/>
    </edge>
    <edge id=":X41_3" function="internal">
        <lane id=":X41_3_0" index="0" speed="6.51" length="9.03" shape="139.60,-604.80 142.05,-605.15 143.80,-606.20 144.85,-607.95 145.20,-610.40"/>
    </edge>
    <edge id=":X41_4" function="internal">
        <lane id=":X41_4_0" index="0" speed="11.11" length="14.40" shape="139.60,-604.80 154.00,-604.80"/>
        <lane id=":X41_4_1" index="1" speed="11.11" length="14.40" shape="139.60,-601.60 154.00,-601.60"/>
    </edge>
    <edge id=":X42_0" function="internal">
        <lane id=":X42_0_0" index="0" speed="11.11" length="14.40" shape="295.20,-596.00 295.20,-610.40"/>
        <lane id=":X42_0_1" index="1" speed="11.11" length="14.40" shape="298.40,-596.00 298.40,-610.40"/>
    </edge>
    <edge id=":X42_2" function="internal">
        <lane id=":X42_2_0" index="0" speed="6.51" length="9.03" shape="298.40,-596.00 298.75,-598.45 299.80,-600.20 301.55,-601.25 304.00,-601.60"/>
    </edge>
    <edge id=":X42_3" function="internal">
        <lane id=":X42_3_0" index="0" speed="6.51" length="9.03" shape="289.60,-604.80 292.05,-605.15 293.80,-606.20 294.85,-607.95 295.20,-610.40"/>
    </edge>
    <edge id=":X42_4" function="internal">
        <lane id=":X42_4_0" index="0" speed="11.11" length="14.40" shape="289.60,-604.80 304.00,-604.80"/>
        <lane id=":X42_4_1" index="1" speed="11.11" length="14.40" shape="289.60,-601.60 304.00,-601.60"/>
    </edge>
    <edge id=":X43_0" function="internal">
        <lane id=":X43_0_0" index="0" speed="11.11" length="14.40" shape="445.20,-596.00 445.20,-610.40"/>
        <lane id=":X43_0_1" index="1" speed="11.11" length="14.40" shape="448.40,-596.00 448.40,-610.40"/>
    </edge>
    <edge id=":X43_2" function="internal">
        <lane id=":X43_2_0" index="0" speed="6.51" length="9.03" shape="448.40,-596.00 448.75,-598.45 449.80,-600.20 451.55,-601.25 454.00,-601.60"/>
    </edge>
    <edge id=":X43_3" function="internal">
        <lane id=":X43_3_0" index="0" speed="6.51" length="9.03" shape="439.60,-604.80 442.05,-605.15 443.80,-606.20 444.85,-607.95 445.20,-610.40"/>
    </edge>
    <edge id=":X43_4" function="internal">
        <lane id=":X43_4_0" index="0" speed="11.11" length="14.40" shape="439.60,-604.80 454.00,-604.80"/>
        <lane id=":X43_4_1" index="1" speed="11.11" length="14.40" shape="439.60,-601.60 454.00,-601.60"/>
    </edge>
    <edge id=":X44_0" function="internal">
        <lane id=":X44_0_0" index="0" speed="11.11" length="14.40" shape="595.20,-596.00 595.20,-610.40"/>
        <lane id=":X44_0_1" index="1" speed="11.11" length="14.40" shape="598.40,-596.00 598.40,-610.40"/>
    </edge>
    <edge id=":X44_2" function="internal">
        <lane id=":X44_2_0" index="0" speed="6.51" length="9.03" shape="598.40,-596.00 598.75,-598.45 599.80,-600.20 601.55,-601.25 604.00,-601.60"/>
    </edge>
    <edge id=":X44_3" function="internal">
        <lane id=":X44_3_0" index="0" speed="6.51" length="9.03" shape="589.60,-604.80 592.05,-605.15 593.80,-606.20 594.85,-607.95 595.20,-610.40"/>
    </edge>
    <edge id=":X44_4" function="internal">
        <lane id=":X44_4_0" index="0" speed="11.11" length="14.40" shape="589.60,-604.80 604.00,-604.80"/>
        <lane id=":X44_4_1" index="1" speed="11.11" length="14.40" shape="589.60,-601.60 604.00,-601.60"/>
    </edge>

    <edge id="In01_X11" from="In01" to="X11" priority="-1">
        <lane id="In01_X11_0" index="0" speed="11.11" length="139.60" shape="0.00,-154.80 139.60,-154.80"/>
        <lane id="In01_X11_1" index="1" speed="11.11" length="139.60" shape="0.00,-151.60 139.60,-151.60"/>
    </edge>
    <edge id="In02_X21" from="In02" to="X21" priority="-1">
        <lane id="In02_X21_0" index="0" speed="11.11" length="139.60" shape="0.00,-304.80 139.60,-304.80"/>
        <lane id="In02_X21_1" index="1" speed="11.11" length="139.60" shape="0.00,-301.60 139.60,-301.60"/>
    </edge>
    <edge id="In03_X31" from="In03" to="X31" priority="-1">
        <lane id="In03_X31_0" index="0" speed="11.11" length="139.60" shape="0.00,-454.80 139.60,-454.80"/>
        <lane id="In03_X31_1" index="1" speed="11.11" length="139.60" shape="0.00,-451.60 139.60,-451.60"/>
    </edge>
    <edge id="In04_X41" from="In04" to="X41" priority="-1">
        <lane id="In04_X41_0" index="0" speed="11.11" length="139.60" shape="0.00,-604.80 139.60,-604.80"/>
        <lane id="In04_X41_1" index="1" speed="11.11" length="139.60" shape="0.00,-601.60 139.60,-601.60"/>
    </edge>
    <edge id="In11_X11" from="In11" to="X11" priority="-1">
        <lane id="In11_X11_0" index="0" speed="11.11" length="146.00" shape="145.20,0.00 145.20,-146.00"/>
        <lane id="In11_X11_1" index="1" speed="11.11" length="146.00" shape="148.40,0.00 148.40,-146.00"/>
    </edge>
    <edge id="In12_X12" from="In12" to="X12" priority="-1">
        <lane id="In12_X12_0" index="0" speed="11.11" length="146.00" shape="295.20,0.00 295.20,-146.00"/>
        <lane id="In12_X12_1" index="1" speed="11.11" length="146.00" shape="298.40,0.00 298.40,-146.00"/>
    </edge>
    <edge id="In13_X13" from="In13" to="X13" priority="-1">
        <lane id="In13_X13_0" index="0" speed="11.11" length="146.00" shape="445.20,0.00 445.20,-146.00"/>
        <lane id="In13_X13_1" index="1" speed="11.11" length="146.00" shape="448.40,0.00 448.40,-146.00"/>
    </edge>
    <edge id="In14_X14" from="In14" to="X14" priority="-1">
        <lane id="In14_X14_0" index="0" speed="11.11" length="146.00" shape="595.20,0.00 595.20,-146.00"/>
        <lane id="In14_X14_1" index="1" speed="11.11" length="146.00" shape="598.40,0.00 598.40,-146.00"/>
    </edge>
    <edge id="X11_X12" from="X11" to="X12" priority="-1">
        <lane id="X11_X12_0" index="0" speed="11.11" length="135.60" shape="154.00,-154.80 289.60,-154.80"/>
        <lane id="X11_X12_1" index="1" speed="11.11" length="135.60" shape="154.00,-151.60 289.60,-151.60"/>
    </edge>
    <edge id="X11_X21" from="X11" to="X21" priority="-1">
        <lane id="X11_X21_0" index="0" speed="11.11" length="135.60" shape="145.20,-160.40 145.20,-296.00"/>
        <lane id="X11_X21_1" index="1" speed="11.11" length="135.60" shape="148.40,-160.40 148.40,-296.00"/>
    </edge>
    <edge id="X12_X13" from="X12" to="X13" priority="-1">
        <lane id="X12_X13_0" index="0" speed="11.11" length="135.60" shape="304.00,-154.80 439.60,-154.80"/>
        <lane id="X12_X13_1" index="1" speed="11.11" length="135.60" shape="304.00,-151.60 439.60,-151.60"/>
    </edge>
    <edge id="X12_X22" from="X12" to="X22" priority="-1">
        <lane id="X12_X22_0" index="0" speed="11.11" length="135.60" shape="295.20,-160.40 295.20,-296.00"/>
        <lane id="X12_X22_1" index="1" speed="11.11" length="135.60" shape="298.40,-160.40 298.40,-296.00"/>
    </edge>
    <edge id="X13_X14" from="X13" to="X14" priority="-1">
        <lane id="X13_X14_0" index="0" speed="11.11" length="135.60" shape="454.00,-154.80 589.60,-154.80"/>
        <lane id="X13_X14_1" index="1" speed="11.11" length="135.60" shape="454.00,-151.60 589.60,-151.60"/>
    </edge>
    <edge id="X13_X23" from="X13" to="X23" priority="-1">
        <lane id="X13_X23_0" index="0" speed="11.11" length="135.60" shape="445.20,-160.40 445.20,-296.00"/>
        <lane id="X13_X23_1" index="1" speed="11.11" length="135.60" shape="448.40,-160.40 448.40,-296.00"/>
    </edge>
    <edge id="X14_Out01" from="X14" to="Out01" priority="-1">
        <lane id="X14_Out01_0" index="0" speed="11.11" length="146.00" shape="604.00,-154.80 750.00,-154.80"/>
        <lane id="X14_Out01_1" index="1" speed="11.11" length="146.00" shape="604.00,-151.60 750.00,-151.60"/>
    </edge>
    <edge id="X14_X24" from="X14" to="X24" priority="-1">
        <lane id="X14_X24_0" index="0" speed="11.11" length="135.60" shape="595.20,-160.40 595.20,-296.00"/>
        <lane id="X14_X24_1" index="1" speed="11.11" length="135.60" shape="598.40,-160.40 598.40,-296.00"/>
    </edge>
    <edge id="X21_X22" from="X21" to="X22" priority="-1">
        <lane id="X21_X22_0" index="0" speed="11.11" length="135.60" shape="154.00,-304.80 289.60,-304.80"/>
        <lane id="X21_X22_1" index="1" speed="11.11" length="135.60" shape="154.00,-301.60 289.60,-301.60"/>
    </edge>
    <edge id="X21_X31" from="X21" to="X31" priority="-1">
        <lane id="X21_X31_0" index="0" speed="11.11" length="135.60" shape="145.20,-310.40 145.20,-446.00"/>
        <lane id="X21_X31_1" index="1" speed="11.11" length="135.60" shape="148.40,-310.40 148.40,-446.00"/>
    </edge>
    <edge id="X22_X23" from="X22" to="X23" priority="-1">
        <lane id="X22_X23_0" index="0" speed="11.11" length="135.60" shape="304.00,-304.80 439.60,-304.80"/>
        <lane id="X22_X23_1" index="1" speed="11.11" length="135.60" shape="304.00,-301.60 439.60,-301.60"/>
    </edge>
    <edge id="X22_X32" from="X22" to="X32" priority="-1">
        <lane id="X22_X32_0" index="0" speed="11.11" length="135.60" shape="295.20,-310.40 295.20,-446.00"/>
        <lane id="X22_X32_1" index="1" speed="11.11" length="135.60" shape="298.40,-310.40 298.40,-446.00"/>
    </edge>
    <edge id="X23_X24" from="X23" to="X24" priority="-1">
        <lane id="X23_X24_0" index="0" speed="11.11" length="135.60" shape="454.00,-304.80 589.60,-304.80"/>
        <lane id="X23_X24_1" index="1" speed="11.11" length="135.60" shape="454.00,-301.60 589.60,-301.60"/>
    </edge>
    <edge id="X23_X33" from="X23" to="X33" priority="-1">
        <lane id="X23_X33_0" index="0" speed="11.11" length="135.60" shape="445.20,-310.40 445.20,-446.00"/>
        <lane id="X23_X33_1" index="1" speed="11.11" length="135.60" shape="448.40,-310.40 448.40,-446.00"/>
    </edge>
    <edge id="X24_Out02" from="X24" to="Out02" priority="-1">
        <lane id="X24_Out02_0" index="0" speed="11.11" length="146.00" shape="604.00,-304.80 750.00,-304.80"/>
        <lane id="X24_Out02_1" index="1" speed="11.11" length="146.00" shape="604.00,-301.60 750.00,-301.60"/>
    </edge>
    <edge id="X24_X34" from="X24" to="X34" priority="-1">
        <lane id="X24_X34_0" index="0" speed="11.11" length="135.60" shape="595.20,-310.40 595.20,-446.00"/>
        <lane id="X24_X34_1" index="1" speed="11.11" length="135.60" shape="598.40,-310.40 598.40,-446.00"/>
    </edge>
    <edge id="X31_X32" from="X31" to="X32" priority="-1">
        <lane id="X31_X32_0" index="0" speed="11.11" length="135.60" shape="154.00,-454.80 289.60,-454.80"/>
        <lane id="X31_X32_1" index="1" speed="11.11" length="135.60" shape="154.00,-451.60 289.60,-451.60"/>
    </edge>
    <edge id="X31_X41" from="X31" to="X41" priority="-1">
        <lane id="X31_X41_0" index="0" speed="11.11" length="135.60" shape="145.20,-460.40 145.20,-596.00"/>
        <lane id="X31_X41_1" index="1" speed="11.11" length="135.60" shape="148.40,-460.40 148.40,-596.00"/>
    </edge>
    <edge id="X32_X33" from="X32" to="X33" priority="-1">
        <lane id="X32_X33_0" index="0" speed="11.11" length="135.60" shape="304.00,-454.80 439.60,-454.80"/>
        <lane id="X32_X33_1" index="1" speed="11.11" length="135.60" shape="304.00,-451.60 439.60,-451.60"/>
    </edge>
    <edge id="X32_X42" from="X32" to="X42" priority="-1">
        <lane id="X32_X42_0" index="0" speed="11.11" length="135.60" shape="295.20,-460.40 295.20,-596.00"/>
        <lane id="X32_X42_1" index="1" speed="11.11" length="135.60" shape="298.40,-460.40 298.40,-596.00"/>
    </edge>
    <edge id="X33_X34" from="X33" to="X34" priority="-1">
        <lane id="X33_X34_0" index="0" speed="11.11" length="135.60" shape="454.00,-454.80 589.60,-454.80"/>
        <lane id="X33_X34_1" index="1" speed="11.11" length="135.60" shape="454.00,-451.60 589.60,-451.60"/>
    </edge>
    <edge id="X33_X43" from="X33" to="X43" priority="-1">
        <lane id="X33_X43_0" index="0" speed="11.11" length="135.60" shape="445.20,-460.40 445.20,-596.00"/>
        <lane id="X33_X43_1" index="1" speed="11.11" length="135.60" shape="448.40,-460.40 448.40,-596.00"/>
    </edge>
    <edge id="X34_Out03" from="X34" to="Out03" priority="-1">
        <lane id="X34_Out03_0" index="0" speed="11.11" length="146.00" shape="604.00,-454.80 750.00,-454.80"/>
        <lane id="X34_Out03_1" index="1" speed="11.11" length="146.00" shape="604.00,-451.60 750.00,-451.60"/>
    </edge>
    <edge id="X34_X44" from="X34" to="X44" priority="-1">
        <lane id="X34_X44_0" index="0" speed="11.11" length="135.60" shape="595.20,-460.40 595.20,-596.00"/>
        <lane id="X34_X44_1" index="1" speed="11.11" length="135.60" shape="598.40,-460.40 598.40,-596.00"/>
    </edge>
    <edge id="X41_Out11" from="X41" to="Out11" priority="-1">
        <lane id="X41_Out11_0" index="0" speed="11.11" length="139.60" shape="145.20,-610.40 145.20,-750.00"/>
        <lane id="X41_Out11_1" index="1" speed="11.11" length="139.60" shape="148.40,-610.40 148.40,-750.00"/>
    </edge>
    <edge id="X41_X42" from="X41" to="X42" priority="-1">
        <lane id="X41_X42_0" index="0" speed="11.11" length="135.60" shape="154.00,-604.80 289.60,-604.80"/>
        <lane id="X41_X42_1" index="1" speed="11.11" length="135.60" shape="154.00,-601.60 289.60,-601.60"/>
    </edge>
    <edge id="X42_Out12" from="X42" to="Out12" priority="-1">
        <lane id="X42_Out12_0" index="0" speed="11.11" length="139.60" shape="295.20,-610.40 295.20,-750.00"/>
        <lane id="X42_Out12_1" index="1" speed="11.11" length="139.60" shape="298.40,-610.40 298.40,-750.00"/>
    </edge>
    <edge id="X42_X43" from="X42" to="X43" priority="-1">
        <lane id="X42_X43_0" index="0" speed="11.11" length="135.60" shape="304.00,-604.80 439.60,-604.80"/>
        <lane id="X42_X43_1" index="1" speed="11.11" length="135.60" shape="304.00,-601.60 439.60,-601.60"/>
    </edge>
    <edge id="X43_Out13" from="X43" to="Out13" priority="-1">
        <lane id="X43_Out13_0" index="0" speed="11.11" length="139.60" shape="445.20,-610.40 445.20,-750.00"/>
        <lane id="X43_Out13_1" index="1" speed="11.11" length="139.60" shape="448.40,-610.40 448.40,-750.00"/>
    </edge>
    <edge id="X43_X44" from="X43" to="X44" priority="-1">
        <lane id="X43_X44_0" index="0" speed="11.11" length="135.60" shape="454.00,-604.80 589.60,-604.80"/>
        <lane id="X43_X44_1" index="1" speed="11.11" length="135.60" shape="454.00,-601.60 589.60,-601.60"/>
    </edge>
    <edge id="X44_Out04" from="X44" to="Out04" priority="-1">
        <lane id="X44_Out04_0" index="0" speed="11.11" length="146.00" shape="604.00,-604.80 750.00,-604.80"/>
        <lane id="X44_Out04_1" index="1" speed="11.11" length="146.00" shape="604.00,-601.60 750.00,-601.60"/>
    </edge>
    <edge id="X44_Out14" from="X44" to="Out14" priority="-1">
        <lane id="X44_Out14_0" index="0" speed="11.11" length="139.60" shape="595.20,-610.40 595.20,-750.00"/>
        <lane id="X44_Out14_1" index="1" speed="11.11" length="139.60" shape="598.40,-610.40 598.40,-750.00"/>
    </edge>

    <tlLogic id="X11" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X12" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X13" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X14" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X21" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X22" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X23" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X24" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X31" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X32" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X33" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X34" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X41" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X42" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X43" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>
    <tlLogic id="X44" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGrrr"/>
        <phase duration="3"  state="yyyrrr"/>
        <phase duration="42" state="rrrGGG"/>
        <phase duration="3"  state="rrryyy"/>
    </tlLogic>

    <junction id="In01" type="dead_end" x="0.00" y="-150.00" incLanes="" intLanes="" shape="0.00,-150.00 0.00,-156.40"/>
    <junction id="In02" type="dead_end" x="0.00" y="-300.00" incLanes="" intLanes="" shape="0.00,-300.00 0.00,-306.40"/>
    <junction id="In03" type="dead_end" x="0.00" y="-450.00" incLanes="" intLanes="" shape="0.00,-450.00 0.00,-456.40"/>
    <junction id="In04" type="dead_end" x="0.00" y="-600.00" incLanes="" intLanes="" shape="0.00,-600.00 0.00,-606.40"/>
    <junction id="In11" type="dead_end" x="150.00" y="0.00" incLanes="" intLanes="" shape="150.00,0.00 143.60,0.00"/>
    <junction id="In12" type="dead_end" x="300.00" y="0.00" incLanes="" intLanes="" shape="300.00,0.00 293.60,0.00"/>
    <junction id="In13" type="dead_end" x="450.00" y="0.00" incLanes="" intLanes="" shape="450.00,0.00 443.60,0.00"/>
    <junction id="In14" type="dead_end" x="600.00" y="0.00" incLanes="" intLanes="" shape="600.00,0.00 593.60,0.00"/>
    <junction id="Out01" type="dead_end" x="750.00" y="-150.00" incLanes="X14_Out01_0 X14_Out01_1" intLanes="" shape="750.00,-156.40 750.00,-150.00"/>
    <junction id="Out02" type="dead_end" x="750.00" y="-300.00" incLanes="X24_Out02_0 X24_Out02_1" intLanes="" shape="750.00,-306.40 750.00,-300.00"/>
    <junction id="Out03" type="dead_end" x="750.00" y="-450.00" incLanes="X34_Out03_0 X34_Out03_1" intLanes="" shape="750.00,-456.40 750.00,-450.00"/>
    <junction id="Out04" type="dead_end" x="750.00" y="-600.00" incLanes="X44_Out04_0 X44_Out04_1" intLanes="" shape="750.00,-606.40 750.00,-600.00"/>
    <junction id="Out11" type="dead_end" x="150.00" y="-750.00" incLanes="X41_Out11_0 X41_Out11_1" intLanes="" shape="143.60,-750.00 150.00,-750.00"/>
    <junction id="Out12" type="dead_end" x="300.00" y="-750.00" incLanes="X42_Out12_0 X42_Out12_1" intLanes="" shape="293.60,-750.00 300.00,-750.00"/>
    <junction id="Out13" type="dead_end" x="450.00" y="-750.00" incLanes="X43_Out13_0 X43_Out13_1" intLanes="" shape="443.60,-750.00 450.00,-750.00"/>
    <junction id="Out14" type="dead_end" x="600.00" y="-750.00" incLanes="X44_Out14_0 X44_Out14_1" intLanes="" shape="593.60,-750.00 600.00,-750.00"/>
    <junction id="X11" type="traffic_light" x="150.00" y="-150.00" incLanes="In11_X11_0 In11_X11_1 In01_X11_0 In01_X11_1" intLanes=":X11_0_0 :X11_0_1 :X11_2_0 :X11_3_0 :X11_4_0 :X11_4_1" shape="143.60,-146.00 150.00,-146.00 150.44,-148.22 151.00,-149.00 151.78,-149.56 152.78,-149.89 154.00,-150.00 154.00,-156.40 151.78,-156.84 151.00,-157.40 150.44,-158.18 150.11,-159.18 150.00,-160.40 143.60,-160.40 143.16,-158.18 142.60,-157.40 141.82,-156.84 140.82,-156.51 139.60,-156.40 139.60,-150.00 141.82,-149.56 142.60,-149.00 143.16,-148.22 143.49,-147.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X12" type="traffic_light" x="300.00" y="-150.00" incLanes="In12_X12_0 In12_X12_1 X11_X12_0 X11_X12_1" intLanes=":X12_0_0 :X12_0_1 :X12_2_0 :X12_3_0 :X12_4_0 :X12_4_1" shape="293.60,-146.00 300.00,-146.00 300.44,-148.22 301.00,-149.00 301.78,-149.56 302.78,-149.89 304.00,-150.00 304.00,-156.40 301.78,-156.84 301.00,-157.40 300.44,-158.18 300.11,-159.18 300.00,-160.40 293.60,-160.40 293.16,-158.18 292.60,-157.40 291.82,-156.84 290.82,-156.51 289.60,-156.40 289.60,-150.00 291.82,-149.56 292.60,-149.00 293.16,-148.22 293.49,-147.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X13" type="traffic_light" x="450.00" y="-150.00" incLanes="In13_X13_0 In13_X13_1 X12_X13_0 X12_X13_1" intLanes=":X13_0_0 :X13_0_1 :X13_2_0 :X13_3_0 :X13_4_0 :X13_4_1" shape="443.60,-146.00 450.00,-146.00 450.44,-148.22 451.00,-149.00 451.78,-149.56 452.78,-149.89 454.00,-150.00 454.00,-156.40 451.78,-156.84 451.00,-157.40 450.44,-158.18 450.11,-159.18 450.00,-160.40 443.60,-160.40 443.16,-158.18 442.60,-157.40 441.82,-156.84 440.82,-156.51 439.60,-156.40 439.60,-150.00 441.82,-149.56 442.60,-149.00 443.16,-148.22 443.49,-147.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X14" type="traffic_light" x="600.00" y="-150.00" incLanes="In14_X14_0 In14_X14_1 X13_X14_0 X13_X14_1" intLanes=":X14_0_0 :X14_0_1 :X14_2_0 :X14_3_0 :X14_4_0 :X14_4_1" shape="593.60,-146.00 600.00,-146.00 600.44,-148.22 601.00,-149.00 601.78,-149.56 602.78,-149.89 604.00,-150.00 604.00,-156.40 601.78,-156.84 601.00,-157.40 600.44,-158.18 600.11,-159.18 600.00,-160.40 593.60,-160.40 593.16,-158.18 592.60,-157.40 591.82,-156.84 590.82,-156.51 589.60,-156.40 589.60,-150.00 591.82,-149.56 592.60,-149.00 593.16,-148.22 593.49,-147.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X21" type="traffic_light" x="150.00" y="-300.00" incLanes="X11_X21_0 X11_X21_1 In02_X21_0 In02_X21_1" intLanes=":X21_0_0 :X21_0_1 :X21_2_0 :X21_3_0 :X21_4_0 :X21_4_1" shape="143.60,-296.00 150.00,-296.00 150.44,-298.22 151.00,-299.00 151.78,-299.56 152.78,-299.89 154.00,-300.00 154.00,-306.40 151.78,-306.84 151.00,-307.40 150.44,-308.18 150.11,-309.18 150.00,-310.40 143.60,-310.40 143.16,-308.18 142.60,-307.40 141.82,-306.84 140.82,-306.51 139.60,-306.40 139.60,-300.00 141.82,-299.56 142.60,-299.00 143.16,-298.22 143.49,-297.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X22" type="traffic_light" x="300.00" y="-300.00" incLanes="X12_X22_0 X12_X22_1 X21_X22_0 X21_X22_1" intLanes=":X22_0_0 :X22_0_1 :X22_2_0 :X22_3_0 :X22_4_0 :X22_4_1" shape="293.60,-296.00 300.00,-296.00 300.44,-298.22 301.00,-299.00 301.78,-299.56 302.78,-299.89 304.00,-300.00 304.00,-306.40 301.78,-306.84 301.00,-307.40 300.44,-308.18 300.11,-309.18 300.00,-310.40 293.60,-310.40 293.16,-308.18 292.60,-307.40 291.82,-306.84 290.82,-306.51 289.60,-306.40 289.60,-300.00 291.82,-299.56 292.60,-299.00 293.16,-298.22 293.49,-297.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X23" type="traffic_light" x="450.00" y="-300.00" incLanes="X13_X23_0 X13_X23_1 X22_X23_0 X22_X23_1" intLanes=":X23_0_0 :X23_0_1 :X23_2_0 :X23_3_0 :X23_4_0 :X23_4_1" shape="443.60,-296.00 450.00,-296.00 450.44,-298.22 451.00,-299.00 451.78,-299.56 452.78,-299.89 454.00,-300.00 454.00,-306.40 451.78,-306.84 451.00,-307.40 450.44,-308.18 450.11,-309.18 450.00,-310.40 443.60,-310.40 443.16,-308.18 442.60,-307.40 441.82,-306.84 440.82,-306.51 439.60,-306.40 439.60,-300.00 441.82,-299.56 442.60,-299.00 443.16,-298.22 443.49,-297.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X24" type="traffic_light" x="600.00" y="-300.00" incLanes="X14_X24_0 X14_X24_1 X23_X24_0 X23_X24_1" intLanes=":X24_0_0 :X24_0_1 :X24_2_0 :X24_3_0 :X24_4_0 :X24_4_1" shape="593.60,-296.00 600.00,-296.00 600.44,-298.22 601.00,-299.00 601.78,-299.56 602.78,-299.89 604.00,-300.00 604.00,-306.40 601.78,-306.84 601.00,-307.40 600.44,-308.18 600.11,-309.18 600.00,-310.40 593.60,-310.40 593.16,-308.18 592.60,-307.40 591.82,-306.84 590.82,-306.51 589.60,-306.40 589.60,-300.00 591.82,-299.56 592.60,-299.00 593.16,-298.22 593.49,-297.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X31" type="traffic_light" x="150.00" y="-450.00" incLanes="X21_X31_0 X21_X31_1 In03_X31_0 In03_X31_1" intLanes=":X31_0_0 :X31_0_1 :X31_2_0 :X31_3_0 :X31_4_0 :X31_4_1" shape="143.60,-446.00 150.00,-446.00 150.44,-448.22 151.00,-449.00 151.78,-449.56 152.78,-449.89 154.00,-450.00 154.00,-456.40 151.78,-456.84 151.00,-457.40 150.44,-458.18 150.11,-459.18 150.00,-460.40 143.60,-460.40 143.16,-458.18 142.60,-457.40 141.82,-456.84 140.82,-456.51 139.60,-456.40 139.60,-450.00 141.82,-449.56 142.60,-449.00 143.16,-448.22 143.49,-447.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X32" type="traffic_light" x="300.00" y="-450.00" incLanes="X22_X32_0 X22_X32_1 X31_X32_0 X31_X32_1" intLanes=":X32_0_0 :X32_0_1 :X32_2_0 :X32_3_0 :X32_4_0 :X32_4_1" shape="293.60,-446.00 300.00,-446.00 300.44,-448.22 301.00,-449.00 301.78,-449.56 302.78,-449.89 304.00,-450.00 304.00,-456.40 301.78,-456.84 301.00,-457.40 300.44,-458.18 300.11,-459.18 300.00,-460.40 293.60,-460.40 293.16,-458.18 292.60,-457.40 291.82,-456.84 290.82,-456.51 289.60,-456.40 289.60,-450.00 291.82,-449.56 292.60,-449.00 293.16,-448.22 293.49,-447.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X33" type="traffic_light" x="450.00" y="-450.00" incLanes="X23_X33_0 X23_X33_1 X32_X33_0 X32_X33_1" intLanes=":X33_0_0 :X33_0_1 :X33_2_0 :X33_3_0 :X33_4_0 :X33_4_1" shape="443.60,-446.00 450.00,-446.00 450.44,-448.22 451.00,-449.00 451.78,-449.56 452.78,-449.89 454.00,-450.00 454.00,-456.40 451.78,-456.84 451.00,-457.40 450.44,-458.18 450.11,-459.18 450.00,-460.40 443.60,-460.40 443.16,-458.18 442.60,-457.40 441.82,-456.84 440.82,-456.51 439.60,-456.40 439.60,-450.00 441.82,-449.56 442.60,-449.00 443.16,-448.22 443.49,-447.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X34" type="traffic_light" x="600.00" y="-450.00" incLanes="X24_X34_0 X24_X34_1 X33_X34_0 X33_X34_1" intLanes=":X34_0_0 :X34_0_1 :X34_2_0 :X34_3_0 :X34_4_0 :X34_4_1" shape="593.60,-446.00 600.00,-446.00 600.44,-448.22 601.00,-449.00 601.78,-449.56 602.78,-449.89 604.00,-450.00 604.00,-456.40 601.78,-456.84 601.00,-457.40 600.44,-458.18 600.11,-459.18 600.00,-460.40 593.60,-460.40 593.16,-458.18 592.60,-457.40 591.82,-456.84 590.82,-456.51 589.60,-456.40 589.60,-450.00 591.82,-449.56 592.60,-449.00 593.16,-448.22 593.49,-447.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X41" type="traffic_light" x="150.00" y="-600.00" incLanes="X31_X41_0 X31_X41_1 In04_X41_0 In04_X41_1" intLanes=":X41_0_0 :X41_0_1 :X41_2_0 :X41_3_0 :X41_4_0 :X41_4_1" shape="143.60,-596.00 150.00,-596.00 150.44,-598.22 151.00,-599.00 151.78,-599.56 152.78,-599.89 154.00,-600.00 154.00,-606.40 151.78,-606.84 151.00,-607.40 150.44,-608.18 150.11,-609.18 150.00,-610.40 143.60,-610.40 143.16,-608.18 142.60,-607.40 141.82,-606.84 140.82,-606.51 139.60,-606.40 139.60,-600.00 141.82,-599.56 142.60,-599.00 143.16,-598.22 143.49,-597.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X42" type="traffic_light" x="300.00" y="-600.00" incLanes="X32_X42_0 X32_X42_1 X41_X42_0 X41_X42_1" intLanes=":X42_0_0 :X42_0_1 :X42_2_0 :X42_3_0 :X42_4_0 :X42_4_1" shape="293.60,-596.00 300.00,-596.00 300.44,-598.22 301.00,-599.00 301.78,-599.56 302.78,-599.89 304.00,-600.00 304.00,-606.40 301.78,-606.84 301.00,-607.40 300.44,-608.18 300.11,-609.18 300.00,-610.40 293.60,-610.40 293.16,-608.18 292.60,-607.40 291.82,-606.84 290.82,-606.51 289.60,-606.40 289.60,-600.00 291.82,-599.56 292.60,-599.00 293.16,-598.22 293.49,-597.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X43" type="traffic_light" x="450.00" y="-600.00" incLanes="X33_X43_0 X33_X43_1 X42_X43_0 X42_X43_1" intLanes=":X43_0_0 :X43_0_1 :X43_2_0 :X43_3_0 :X43_4_0 :X43_4_1" shape="443.60,-596.00 450.00,-596.00 450.44,-598.22 451.00,-599.00 451.78,-599.56 452.78,-599.89 454.00,-600.00 454.00,-606.40 451.78,-606.84 451.00,-607.40 450.44,-608.18 450.11,-609.18 450.00,-610.40 443.60,-610.40 443.16,-608.18 442.60,-607.40 441.82,-606.84 440.82,-606.51 439.60,-606.40 439.60,-600.00 441.82,-599.56 442.60,-599.00 443.16,-598.22 443.49,-597.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>
    <junction id="X44" type="traffic_light" x="600.00" y="-600.00" incLanes="X34_X44_0 X34_X44_1 X43_X44_0 X43_X44_1" intLanes=":X44_0_0 :X44_0_1 :X44_2_0 :X44_3_0 :X44_4_0 :X44_4_1" shape="593.60,-596.00 600.00,-596.00 600.44,-598.22 601.00,-599.00 601.78,-599.56 602.78,-599.89 604.00,-600.00 604.00,-606.40 601.78,-606.84 601.00,-607.40 600.44,-608.18 600.11,-609.18 600.00,-610.40 593.60,-610.40 593.16,-608.18 592.60,-607.40 591.82,-606.84 590.82,-606.51 589.60,-606.40 589.60,-600.00 591.82,-599.56 592.60,-599.00 593.16,-598.22 593.49,-597.22">
        <request index="0" response="111000" foes="111000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="110000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="000011" cont="0"/>
        <request index="4" response="000000" foes="000111" cont="0"/>
        <request index="5" response="000000" foes="000111" cont="0"/>
    </junction>

    <connection from="In01_X11" to="X11_X21" fromLane="0" toLane="0" via=":X11_3_0" tl="X11" linkIndex="3" dir="r" state="O"/>
    <connection from="In01_X11" to="X11_X12" fromLane="0" toLane="0" via=":X11_4_0" tl="X11" linkIndex="4" dir="s" state="O"/>
    <connection from="In01_X11" to="X11_X12" fromLane="1" toLane="1" via=":X11_4_1" tl="X11" linkIndex="5" dir="s" state="O"/>
    <connection from="In02_X21" to="X21_X31" fromLane="0" toLane="0" via=":X21_3_0" tl="X21" linkIndex="3" dir="r" state="O"/>
    <connection from="In02_X21" to="X21_X22" fromLane="0" toLane="0" via=":X21_4_0" tl="X21" linkIndex="4" dir="s" state="O"/>
    <connection from="In02_X21" to="X21_X22" fromLane="1" toLane="1" via=":X21_4_1" tl="X21" linkIndex="5" dir="s" state="O"/>
    <connection from="In03_X31" to="X31_X41" fromLane="0" toLane="0" via=":X31_3_0" tl="X31" linkIndex="3" dir="r" state="O"/>
    <connection from="In03_X31" to="X31_X32" fromLane="0" toLane="0" via=":X31_4_0" tl="X31" linkIndex="4" dir="s" state="O"/>
    <connection from="In03_X31" to="X31_X32" fromLane="1" toLane="1" via=":X31_4_1" tl="X31" linkIndex="5" dir="s" state="O"/>
    <connection from="In04_X41" to="X41_Out11" fromLane="0" toLane="0" via=":X41_3_0" tl="X41" linkIndex="3" dir="r" state="O"/>
    <connection from="In04_X41" to="X41_X42" fromLane="0" toLane="0" via=":X41_4_0" tl="X41" linkIndex="4" dir="s" state="O"/>
    <connection from="In04_X41" to="X41_X42" fromLane="1" toLane="1" via=":X41_4_1" tl="X41" linkIndex="5" dir="s" state="O"/>
    <connection from="In11_X11" to="X11_X21" fromLane="0" toLane="0" via=":X11_0_0" tl="X11" linkIndex="0" dir="s" state="o"/>
    <connection from="In11_X11" to="X11_X21" fromLane="1" toLane="1" via=":X11_0_1" tl="X11" linkIndex="1" dir="s" state="o"/>
    <connection from="In11_X11" to="X11_X12" fromLane="1" toLane="1" via=":X11_2_0" tl="X11" linkIndex="2" dir="l" state="o"/>
    <connection from="In12_X12" to="X12_X22" fromLane="0" toLane="0" via=":X12_0_0" tl="X12" linkIndex="0" dir="s" state="o"/>
    <connection from="In12_X12" to="X12_X22" fromLane="1" toLane="1" via=":X12_0_1" tl="X12" linkIndex="1" dir="s" state="o"/>
    <connection from="In12_X12" to="X12_X13" fromLane="1" toLane="1" via=":X12_2_0" tl="X12" linkIndex="2" dir="l" state="o"/>
    <connection from="In13_X13" to="X13_X23" fromLane="0" toLane="0" via=":X13_0_0" tl="X13" linkIndex="0" dir="s" state="o"/>
    <connection from="In13_X13" to="X13_X23" fromLane="1" toLane="1" via=":X13_0_1" tl="X13" linkIndex="1" dir="s" state="o"/>
    <connection from="In13_X13" to="X13_X14" fromLane="1" toLane="1" via=":X13_2_0" tl="X13" linkIndex="2" dir="l" state="o"/>
    <connection from="In14_X14" to="X14_X24" fromLane="0" toLane="0" via=":X14_0_0" tl="X14" linkIndex="0" dir="s" state="o"/>
    <connection from="In14_X14" to="X14_X24" fromLane="1" toLane="1" via=":X14_0_1" tl="X14" linkIndex="1" dir="s" state="o"/>
    <connection from="In14_X14" to="X14_Out01" fromLane="1" toLane="1" via=":X14_2_0" tl="X14" linkIndex="2" dir="l" state="o"/>
    <connection from="X11_X12" to="X12_X22" fromLane="0" toLane="0" via=":X12_3_0" tl="X12" linkIndex="3" dir="r" state="O"/>
    <connection from="X11_X12" to="X12_X13" fromLane="0" toLane="0" via=":X12_4_0" tl="X12" linkIndex="4" dir="s" state="O"/>
    <connection from="X11_X12" to="X12_X13" fromLane="1" toLane="1" via=":X12_4_1" tl="X12" linkIndex="5" dir="s" state="O"/>
    <connection from="X11_X21" to="X21_X31" fromLane="0" toLane="0" via=":X21_0_0" tl="X21" linkIndex="0" dir="s" state="o"/>
    <connection from="X11_X21" to="X21_X31" fromLane="1" toLane="1" via=":X21_0_1" tl="X21" linkIndex="1" dir="s" state="o"/>
    <connection from="X11_X21" to="X21_X22" fromLane="1" toLane="1" via=":X21_2_0" tl="X21" linkIndex="2" dir="l" state="o"/>
    <connection from="X12_X13" to="X13_X23" fromLane="0" toLane="0" via=":X13_3_0" tl="X13" linkIndex="3" dir="r" state="O"/>
    <connection from="X12_X13" to="X13_X14" fromLane="0" toLane="0" via=":X13_4_0" tl="X13" linkIndex="4" dir="s" state="O"/>
    <connection from="X12_X13" to="X13_X14" fromLane="1" toLane="1" via=":X13_4_1" tl="X13" linkIndex="5" dir="s" state="O"/>
    <connection from="X12_X22" to="X22_X32" fromLane="0" toLane="0" via=":X22_0_0" tl="X22" linkIndex="0" dir="s" state="o"/>
    <connection from="X12_X22" to="X22_X32" fromLane="1" toLane="1" via=":X22_0_1" tl="X22" linkIndex="1" dir="s" state="o"/>
    <connection from="X12_X22" to="X22_X23" fromLane="1" toLane="1" via=":X22_2_0" tl="X22" linkIndex="2" dir="l" state="o"/>
    <connection from="X13_X14" to="X14_X24" fromLane="0" toLane="0" via=":X14_3_0" tl="X14" linkIndex="3" dir="r" state="O"/>
    <connection from="X13_X14" to="X14_Out01" fromLane="0" toLane="0" via=":X14_4_0" tl="X14" linkIndex="4" dir="s" state="O"/>
    <connection from="X13_X14" to="X14_Out01" fromLane="1" toLane="1" via=":X14_4_1" tl="X14" linkIndex="5" dir="s" state="O"/>
    <connection from="X13_X23" to="X23_X33" fromLane="0" toLane="0" via=":X23_0_0" tl="X23" linkIndex="0" dir="s" state="o"/>
    <connection from="X13_X23" to="X23_X33" fromLane="1" toLane="1" via=":X23_0_1" tl="X23" linkIndex="1" dir="s" state="o"/>
    <connection from="X13_X23" to="X23_X24" fromLane="1" toLane="1" via=":X23_2_0" tl="X23" linkIndex="2" dir="l" state="o"/>
    <connection from="X14_X24" to="X24_X34" fromLane="0" toLane="0" via=":X24_0_0" tl="X24" linkIndex="0" dir="s" state="o"/>
    <connection from="X14_X24" to="X24_X34" fromLane="1" toLane="1" via=":X24_0_1" tl="X24" linkIndex="1" dir="s" state="o"/>
    <connection from="X14_X24" to="X24_Out02" fromLane="1" toLane="1" via=":X24_2_0" tl="X24" linkIndex="2" dir="l" state="o"/>
    <connection from="X21_X22" to="X22_X32" fromLane="0" toLane="0" via=":X22_3_0" tl="X22" linkIndex="3" dir="r" state="O"/>
    <connection from="X21_X22" to="X22_X23" fromLane="0" toLane="0" via=":X22_4_0" tl="X22" linkIndex="4" dir="s" state="O"/>
    <connection from="X21_X22" to="X22_X23" fromLane="1" toLane="1" via=":X22_4_1" tl="X22" linkIndex="5" dir="s" state="O"/>
    <connection from="X21_X31" to="X31_X41" fromLane="0" toLane="0" via=":X31_0_0" tl="X31" linkIndex="0" dir="s" state="o"/>
    <connection from="X21_X31" to="X31_X41" fromLane="1" toLane="1" via=":X31_0_1" tl="X31" linkIndex="1" dir="s" state="o"/>
    <connection from="X21_X31" to="X31_X32" fromLane="1" toLane="1" via=":X31_2_0" tl="X31" linkIndex="2" dir="l" state="o"/>
    <connection from="X22_X23" to="X23_X33" fromLane="0" toLane="0" via=":X23_3_0" tl="X23" linkIndex="3" dir="r" state="O"/>
    <connection from="X22_X23" to="X23_X24" fromLane="0" toLane="0" via=":X23_4_0" tl="X23" linkIndex="4" dir="s" state="O"/>
    <connection from="X22_X23" to="X23_X24" fromLane="1" toLane="1" via=":X23_4_1" tl="X23" linkIndex="5" dir="s" state="O"/>
    <connection from="X22_X32" to="X32_X42" fromLane="0" toLane="0" via=":X32_0_0" tl="X32" linkIndex="0" dir="s" state="o"/>
    <connection from="X22_X32" to="X32_X42" fromLane="1" toLane="1" via=":X32_0_1" tl="X32" linkIndex="1" dir="s" state="o"/>
    <connection from="X22_X32" to="X32_X33" fromLane="1" toLane="1" via=":X32_2_0" tl="X32" linkIndex="2" dir="l" state="o"/>
    <connection from="X23_X24" to="X24_X34" fromLane="0" toLane="0" via=":X24_3_0" tl="X24" linkIndex="3" dir="r" state="O"/>
    <connection from="X23_X24" to="X24_Out02" fromLane="0" toLane="0" via=":X24_4_0" tl="X24" linkIndex="4" dir="s" state="O"/>
    <connection from="X23_X24" to="X24_Out02" fromLane="1" toLane="1" via=":X24_4_1" tl="X24" linkIndex="5" dir="s" state="O"/>
    <connection from="X23_X33" to="X33_X43" fromLane="0" toLane="0" via=":X33_0_0" tl="X33" linkIndex="0" dir="s" state="o"/>
    <connection from="X23_X33" to="X33_X43" fromLane="1" toLane="1" via=":X33_0_1" tl="X33" linkIndex="1" dir="s" state="o"/>
    <connection from="X23_X33" to="X33_X34" fromLane="1" toLane="1" via=":X33_2_0" tl="X33" linkIndex="2" dir="l" state="o"/>
    <connection from="X24_X34" to="X34_X44" fromLane="0" toLane="0" via=":X34_0_0" tl="X34" linkIndex="0" dir="s" state="o"/>
    <connection from="X24_X34" to="X34_X44" fromLane="1" toLane="1" via=":X34_0_1" tl="X34" linkIndex="1" dir="s" state="o"/>
    <connection from="X24_X34" to="X34_Out03" fromLane="1" toLane="1" via=":X34_2_0" tl="X34" linkIndex="2" dir="l" state="o"/>
    <connection from="X31_X32" to="X32_X42" fromLane="0" toLane="0" via=":X32_3_0" tl="X32" linkIndex="3" dir="r" state="O"/>
    <connection from="X31_X32" to="X32_X33" fromLane="0" toLane="0" via=":X32_4_0" tl="X32" linkIndex="4" dir="s" state="O"/>
    <connection from="X31_X32" to="X32_X33" fromLane="1" toLane="1" via=":X32_4_1" tl="X32" linkIndex="5" dir="s" state="O"/>
    <connection from="X31_X41" to="X41_Out11" fromLane="0" toLane="0" via=":X41_0_0" tl="X41" linkIndex="0" dir="s" state="o"/>
    <connection from="X31_X41" to="X41_Out11" fromLane="1" toLane="1" via=":X41_0_1" tl="X41" linkIndex="1" dir="s" state="o"/>
    <connection from="X31_X41" to="X41_X42" fromLane="1" toLane="1" via=":X41_2_0" tl="X41" linkIndex="2" dir="l" state="o"/>
    <connection from="X32_X33" to="X33_X43" fromLane="0" toLane="0" via=":X33_3_0" tl="X33" linkIndex="3" dir="r" state="O"/>
    <connection from="X32_X33" to="X33_X34" fromLane="0" toLane="0" via=":X33_4_0" tl="X33" linkIndex="4" dir="s" state="O"/>
    <connection from="X32_X33" to="X33_X34" fromLane="1" toLane="1" via=":X33_4_1" tl="X33" linkIndex="5" dir="s" state="O"/>
    <connection from="X32_X42" to="X42_Out12" fromLane="0" toLane="0" via=":X42_0_0" tl="X42" linkIndex="0" dir="s" state="o"/>
    <connection from="X32_X42" to="X42_Out12" fromLane="1" toLane="1" via=":X42_0_1" tl="X42" linkIndex="1" dir="s" state="o"/>
    <connection from="X32_X42" to="X42_X43" fromLane="1" toLane="1" via=":X42_2_0" tl="X42" linkIndex="2" dir="l" state="o"/>
    <connection from="X33_X34" to="X34_X44" fromLane="0" toLane="0" via=":X34_3_0" tl="X34" linkIndex="3" dir="r" state="O"/>
    <connection from="X33_X34" to="X34_Out03" fromLane="0" toLane="0" via=":X34_4_0" tl="X34" linkIndex="4" dir="s" state="O"/>
    <connection from="X33_X34" to="X34_Out03" fromLane="1" toLane="1" via=":X34_4_1" tl="X34" linkIndex="5" dir="s" state="O"/>
    <connection from="X33_X43" to="X43_Out13" fromLane="0" toLane="0" via=":X43_0_0" tl="X43" linkIndex="0" dir="s" state="o"/>
    <connection from="X33_X43" to="X43_Out13" fromLane="1" toLane="1" via=":X43_0_1" tl="X43" linkIndex="1" dir="s" state="o"/>
    <connection from="X33_X43" to="X43_X44" fromLane="1" toLane="1" via=":X43_2_0" tl="X43" linkIndex="2" dir="l" state="o"/>
    <connection from="X34_X44" to="X44_Out14" fromLane="0" toLane="0" via=":X44_0_0" tl="X44" linkIndex="0" dir="s" state="o"/>
    <connection from="X34_X44" to="X44_Out14" fromLane="1" toLane="1" via=":X44_0_1" tl="X44" linkIndex="1" dir="s" state="o"/>
    <connection from="X34_X44" to="X44_Out04" fromLane="1" toLane="1" via=":X44_2_0" tl="X44" linkIndex="2" dir="l" state="o"/>
    <connection from="X41_X42" to="X42_Out12" fromLane="0" toLane="0" via=":X42_3_0" tl="X42" linkIndex="3" dir="r" state="O"/>
    <connection from="X41_X42" to="X42_X43" fromLane="0" toLane="0" via=":X42_4_0" tl="X42" linkIndex="4" dir="s" state="O"/>
    <connection from="X41_X42" to="X42_X43" fromLane="1" toLane="1" via=":X42_4_1" tl="X42" linkIndex="5" dir="s" state="O"/>
    <connection from="X42_X43" to="X43_Out13" fromLane="0" toLane="0" via=":X43_3_0" tl="X43" linkIndex="3" dir="r" state="O"/>
    <connection from="X42_X43" to="X43_X44" fromLane="0" toLane="0" via=":X43_4_0" tl="X43" linkIndex="4" dir="s" state="O"/>
    <connection from="X42_X43" to="X43_X44" fromLane="1" toLane="1" via=":X43_4_1" tl="X43" linkIndex="5" dir="s" state="O"/>
    <connection from="X43_X44" to="X44_Out14" fromLane="0" toLane="0" via=":X44_3_0" tl="X44" linkIndex="3" dir="r" state="O"/>
    <connection from="X43_X44" to="X44_Out04" fromLane="0" toLane="0" via=":X44_4_0" tl="X44" linkIndex="4" dir="s" state="O"/>
    <connection from="X43_X44" to="X44_Out04" fromLane="1" toLane="1" via=":X44_4_1" tl="X44" linkIndex="5" dir="s" state="O"/>

    <connection from=":X11_0" to="X11_X21" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X11_0" to="X11_X21" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X11_2" to="X11_X12" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X11_3" to="X11_X21" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X11_4" to="X11_X12" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X11_4" to="X11_X12" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X12_0" to="X12_X22" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X12_0" to="X12_X22" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X12_2" to="X12_X13" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X12_3" to="X12_X22" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X12_4" to="X12_X13" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X12_4" to="X12_X13" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X13_0" to="X13_X23" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X13_0" to="X13_X23" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X13_2" to="X13_X14" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X13_3" to="X13_X23" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X13_4" to="X13_X14" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X13_4" to="X13_X14" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X14_0" to="X14_X24" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X14_0" to="X14_X24" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X14_2" to="X14_Out01" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X14_3" to="X14_X24" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X14_4" to="X14_Out01" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X14_4" to="X14_Out01" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X21_0" to="X21_X31" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X21_0" to="X21_X31" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X21_2" to="X21_X22" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X21_3" to="X21_X31" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X21_4" to="X21_X22" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X21_4" to="X21_X22" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X22_0" to="X22_X32" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X22_0" to="X22_X32" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X22_2" to="X22_X23" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X22_3" to="X22_X32" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X22_4" to="X22_X23" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X22_4" to="X22_X23" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X23_0" to="X23_X33" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X23_0" to="X23_X33" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X23_2" to="X23_X24" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X23_3" to="X23_X33" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X23_4" to="X23_X24" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X23_4" to="X23_X24" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X24_0" to="X24_X34" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X24_0" to="X24_X34" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X24_2" to="X24_Out02" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X24_3" to="X24_X34" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X24_4" to="X24_Out02" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X24_4" to="X24_Out02" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X31_0" to="X31_X41" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X31_0" to="X31_X41" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X31_2" to="X31_X32" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X31_3" to="X31_X41" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X31_4" to="X31_X32" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X31_4" to="X31_X32" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X32_0" to="X32_X42" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X32_0" to="X32_X42" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X32_2" to="X32_X33" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X32_3" to="X32_X42" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X32_4" to="X32_X33" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X32_4" to="X32_X33" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X33_0" to="X33_X43" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X33_0" to="X33_X43" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X33_2" to="X33_X34" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X33_3" to="X33_X43" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X33_4" to="X33_X34" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X33_4" to="X33_X34" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X34_0" to="X34_X44" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X34_0" to="X34_X44" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X34_2" to="X34_Out03" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X34_3" to="X34_X44" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X34_4" to="X34_Out03" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X34_4" to="X34_Out03" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X41_0" to="X41_Out11" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X41_0" to="X41_Out11" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X41_2" to="X41_X42" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X41_3" to="X41_Out11" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X41_4" to="X41_X42" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X41_4" to="X41_X42" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X42_0" to="X42_Out12" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X42_0" to="X42_Out12" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X42_2" to="X42_X43" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X42_3" to="X42_Out12" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X42_4" to="X42_X43" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X42_4" to="X42_X43" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X43_0" to="X43_Out13" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X43_0" to="X43_Out13" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X43_2" to="X43_X44" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X43_3" to="X43_Out13" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X43_4" to="X43_X44" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X43_4" to="X43_X44" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X44_0" to="X44_Out14" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X44_0" to="X44_Out14" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":X44_2" to="X44_Out04" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":X44_3" to="X44_Out14" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":X44_4" to="X44_Out04" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":X44_4" to="X44_Out04" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
